#!/usr/bin/python3
"""The demo's report: a simulated run mapped from rigd's log, against the simulator's truth.

usage: demo_report.py --run RUNDIR --bench BENCHDIR --map LABEL=DIR [--map ...] --out DIR

RUNDIR is a rigsim run folder (truth.tum, scene.pcd, run.yaml, run.lcm), BENCHDIR what
tools/bench left (rigd.lcm, bench.json), each DIR a rigmap output folder. Writes DIR/report.md
with the metrics of tools/rigeval/slam.py, DIR/trajectory.png, DIR/map.png, DIR/speed.png
and DIR/report.json.

Clocks: rigsim's truth is on the simulated CLOCK_MONOTONIC, rigd's log (and so the mapper's
trajectory) on this machine's, because rigreplay played the run in real time. The offset
between the two is measured on the data: the same MSOP datagram (same header time) has a
receive stamp in both logs; the median difference is the offset (it includes the replay's
own send-to-receive latency, tens of microseconds).
"""
import argparse
import json
import os
import struct
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "rigeval"))
import slam  # noqa: E402  (tools/rigeval/slam.py: the evaluation's metrics)

LCM_SYNC = 0xEDA1DA01
MSOP_CHANNEL = b"RS16_MSOP"


def lcm_events(path, channel):
    """(timestamp, data) of every whole event on `channel` in an LCM log (big-endian:
    sync u32, eventnum i64, timestamp i64, channel length i32, data length i32, channel,
    data). A log cut short ends at its last whole event."""
    with open(path, "rb") as f:
        buf = f.read()
    pos, n = 0, len(buf)
    while pos + 28 <= n:
        sync, _, ts, clen, dlen = struct.unpack_from(">IqqII", buf, pos)
        if sync != LCM_SYNC:
            raise ValueError(f"{path}: bad sync word at byte {pos}")
        start = pos + 28
        if start + clen + dlen > n:
            break
        if buf[start:start + clen] == channel:
            yield ts, buf[start + clen:start + clen + dlen]
        pos = start + clen + dlen


def msop_stamps(path):
    """device_time_ns -> recv_ns of the MSOP datagrams of a log. rig.lidar_packet_t starts
    with its 8-byte fingerprint, then recv_ns, recv_user_ns, device_time_ns (int64, BE)."""
    out = {}
    for _, data in lcm_events(path, MSOP_CHANNEL):
        recv_ns, _, dev_ns = struct.unpack_from(">qqq", data, 8)
        if dev_ns:
            out[dev_ns] = recv_ns
    return out


def replay_offset_s(run_lcm, rigd_lcm):
    sim = msop_stamps(run_lcm)
    real = msop_stamps(rigd_lcm)
    common = sorted(set(sim) & set(real))
    if not common:
        raise SystemExit("demo_report: no MSOP datagram of the run is in rigd's log")
    d = np.array([real[k] - sim[k] for k in common], dtype=float)
    return float(np.median(d)) * 1e-9, {
        "matched_datagrams": len(common), "sim_datagrams": len(sim),
        "spread_p99_us": float(np.percentile(np.abs(d - np.median(d)), 99)) * 1e-3}


def shifted_truth_dir(run, out, offset_s):
    """A run folder view whose truth.tum is on rigd's clock (scene.pcd linked)."""
    d = os.path.join(out, "truth-on-rigd-clock")
    os.makedirs(d, exist_ok=True)
    t = slam.read_tum(os.path.join(run, "truth.tum"))
    slam.write_tum(os.path.join(d, "truth.tum"), slam.Trajectory(t.t + offset_s, t.p, t.q))
    link = os.path.join(d, "scene.pcd")
    if not os.path.exists(link):
        os.symlink(os.path.abspath(os.path.join(run, "scene.pcd")), link)
    return d


def run_stats(run):
    """The numbers of run.yaml's statistics block, as floats."""
    stats = slam.read_run_yaml(run).get("statistics") or {}
    return {k: float(v) for k, v in stats.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)}


def world_poses(est, truth):
    q_wm, p_wm = slam.map_to_world(est, truth)
    p = slam.quat_rotate(np.broadcast_to(q_wm, (len(est.p), 4)), est.p) + p_wm
    return p, q_wm, p_wm


def plot_trajectory(path, truth, maps):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(12, 5))
    sel = (truth.t >= min(e.t[0] for _, e, _ in maps)) & (truth.t <= max(e.t[-1] for _, e, _ in maps))
    ax[0].plot(truth.p[sel, 0], truth.p[sel, 1], "k-", lw=2, label="truth")
    ax[1].plot(truth.t[sel] - truth.t[sel][0], truth.p[sel, 2], "k-", lw=2, label="truth")
    for label, est, _ in maps:
        p, _, _ = world_poses(est, truth)
        ax[0].plot(p[:, 0], p[:, 1], "-", lw=1, label=label)
        ax[1].plot(est.t - truth.t[sel][0], p[:, 2], "-", lw=1, label=label)
    ax[0].set_xlabel("x [m]"), ax[0].set_ylabel("y [m]"), ax[0].axis("equal")
    ax[0].set_title("lidar trajectory, top view (world frame)")
    ax[1].set_xlabel("t [s]"), ax[1].set_ylabel("z [m]"), ax[1].set_title("height")
    for a in ax:
        a.grid(True), a.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_map(path, scene, est, truth, map_xyz, label):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    q_wm, p_wm = slam.map_to_world(est.dedupe(), truth)
    world = slam.quat_rotate(np.broadcast_to(q_wm, (len(map_xyz), 4)), map_xyz) + p_wm
    world = slam.voxel_filter(world, 0.15)
    fig, ax = plt.subplots(1, 2, figsize=(13, 5.5))
    s = scene[:: max(1, len(scene) // 60000)]
    ax[0].scatter(s[:, 0], s[:, 1], s=0.2, c="0.8", label="true scene")
    sc = ax[0].scatter(world[:, 0], world[:, 1], s=0.3, c=world[:, 2], cmap="viridis")
    ax[0].plot(truth.p[:, 0], truth.p[:, 1], "r-", lw=1, label="true path")
    fig.colorbar(sc, ax=ax[0], label="z [m]")
    ax[0].set_title(f"{label} map (top view), true scene in grey")
    ax[0].axis("equal"), ax[0].legend(loc="upper right")
    ax[1].scatter(s[:, 0], s[:, 2], s=0.2, c="0.8")
    ax[1].scatter(world[:, 0], world[:, 2], s=0.3, c=world[:, 1], cmap="plasma")
    ax[1].set_title("side view (x, z)"), ax[1].axis("equal")
    for a in ax:
        a.set_xlabel("x [m]"), a.grid(True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_speed(path, truth, maps):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 1, figsize=(12, 7), sharex=True)
    t0 = min(e.t[0] for _, e, _ in maps)
    grid = np.arange(t0, max(e.t[-1] for _, e, _ in maps), 0.01)
    pt, qt = truth.at(grid)
    lin_t, ang_t = slam.interval_speeds(pt[:-1], qt[:-1], pt[1:], qt[1:], 0.01)
    ax[0].plot(grid[1:] - t0, lin_t, "k-", lw=2, label="truth")
    ax[1].plot(grid[1:] - t0, ang_t, "k-", lw=2, label="truth")
    for label, est, _ in maps:
        pe, qe = est.dedupe().at(grid)
        lin, ang = slam.interval_speeds(pe[:-1], qe[:-1], pe[1:], qe[1:], 0.01)
        ax[0].plot(grid[1:] - t0, lin, "-", lw=1, label=label)
        ax[1].plot(grid[1:] - t0, ang, "-", lw=1, label=label)
    ax[0].set_ylabel("linear speed [m/s]"), ax[1].set_ylabel("angular speed [rad/s]")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.grid(True), a.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fmt(v, f="%.3f"):
    return "–" if v is None else f % v


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 epilog="Exit status: 0 ok (a degraded run too), 1 failure, 2 usage or bad input.")
    ap.add_argument("--run", required=True)
    ap.add_argument("--bench", required=True)
    ap.add_argument("--map", action="append", required=True, metavar="LABEL=DIR")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    for f in ("truth.tum", "scene.pcd", "run.yaml", "run.lcm"):
        if not os.path.exists(os.path.join(a.run, f)):
            print(f"demo_report.py: {a.run}/{f} is missing", file=sys.stderr)
            return 2  # bad input (util/exit_codes.hpp)
    offset_s, match = replay_offset_s(os.path.join(a.run, "run.lcm"),
                                      os.path.join(a.bench, "rigd.lcm"))
    view = shifted_truth_dir(a.run, a.out, offset_s)
    truth = slam.read_tum(os.path.join(view, "truth.tum"))
    scene = slam.read_pcd(os.path.join(view, "scene.pcd"))
    bench = json.load(open(os.path.join(a.bench, "bench.json")))
    results, maps = {}, []
    for spec in a.map:
        label, d = spec.split("=", 1)
        res = slam.evaluate_output(view, d, scene=scene, along_samples=False)
        results[label] = res
        if res.get("ok"):
            maps.append((label, slam.read_tum(os.path.join(d, "trajectory.tum")), d))
    if maps:
        plot_trajectory(os.path.join(a.out, "trajectory.png"), truth, maps)
        plot_speed(os.path.join(a.out, "speed.png"), truth, maps)
        # The map picture of each method (map.png: the first, usually SAAVE-Stretch-SLAM).
        for i, (label, est, d) in enumerate(maps):
            name = "map.png" if i == 0 else "map-%s.png" % label.lower()
            plot_map(os.path.join(a.out, name), scene, est, truth,
                     slam.read_pcd(os.path.join(d, "map.pcd")), label)
    st = run_stats(a.run)
    report = {"run": a.run, "replay_clock_offset_s": offset_s, "clock_match": match,
              "run_statistics": st, "bench": bench, "results": results}
    with open(os.path.join(a.out, "report.json"), "w") as f:
        json.dump(report, f, indent=1)

    lines = ["# tumble demo: a simulated tumble through rigd, mapped by rigmap", "",
             f"Run `{a.run}`: {fmt(st.get('duration_s'), '%.1f')} s, max angular speed "
             f"{fmt(st.get('max_omega_radps'), '%.2f')} rad/s, max acceleration "
             f"{fmt(st.get('max_accel_mps2'), '%.0f')} m/s², MTi-30 saturation episodes "
             f"{fmt(st.get('mti30_sat_episodes'), '%.0f')} ({fmt(st.get('mti30_sat_time_s'), '%.2f')} s), "
             f"displacement {fmt(st.get('displacement_m'), '%.1f')} m.", "",
             "## Through the daemon", "",
             f"rigreplay played the run in real time into rigd; lcm-logger recorded rigd's LCM "
             f"stream. {match['matched_datagrams']} of {match['sim_datagrams']} MSOP datagrams "
             f"matched between the run and rigd's log (replay clock offset "
             f"{offset_s:.6f} s, spread p99 {match['spread_p99_us']:.0f} µs).", "",
             "```", json.dumps({k: bench.get(k) for k in ("arrived_lcm", "cpu_fraction_of_core",
                                                           "max_rss_mib", "latency", "lost")
                                if k in bench}, indent=1), "```", "",
             "## Mapping (rigmap on rigd's log)", "",
             "| method | start-to-end translation [m] | rotation [rad] | map overlap (0.25 m) "
             "| failure | boundary linear speed error, median [m/s] | angular [rad/s] "
             "| mapper real-time factor |",
             "|---|---|---|---|---|---|---|---|"]
    for label, r in results.items():
        if not r.get("ok"):
            lines.append(f"| {label} | failed: {r.get('reason')} | | | | | | |")
            continue
        b = r.get("boundary", {})
        lin = np.median(b["linear_mps"]) if b.get("linear_mps") else None
        ang = np.median(b["angular_radps"]) if b.get("angular_radps") else None
        m = r.get("map", {})
        lines.append(f"| {label} | {fmt(r['start_end_translation_m'])} | "
                     f"{fmt(r['start_end_rotation_rad'])} | {fmt(m.get('overlap'))} | "
                     f"{'yes' if m.get('failure') else 'no'} | {fmt(lin)} | {fmt(ang)} | "
                     f"{fmt((r.get('mapper') or {}).get('real_time_factor'), '%.2f')} |")
    lines += ["", "Definitions: docs/slam-evaluation.md (tools/rigeval/slam.py computes them).",
              "", "![trajectory](trajectory.png)", "", "![speed](speed.png)", ""]
    lines += ["![map %s](%s)" % (label, "map.png" if i == 0 else "map-%s.png" % label.lower())
              for i, (label, _, _) in enumerate(maps)] + [""]
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines[:40]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
