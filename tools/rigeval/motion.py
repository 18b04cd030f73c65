#!/usr/bin/python3
"""rigeval motion: how far the rig turns per scan, and how far KISS-ICP's constant-velocity
prediction is off, measured on runs' truth.tum (docs/slam-evaluation.md "Why KISS-ICP fails").

Scans are taken as consecutive poses of the truth every 1/scan-rate s (the RS-16 at 600 rpm:
10 Hz; the scans' phase against the motion does not matter at this resolution). Per scan k:
  * rotation: the angle of R_k^T R_(k+1) [rad] (and the travel |p_(k+1) - p_k| [m]);
  * the constant-velocity prediction error: KISS-ICP predicts T_(k+1) = T_k D_k with
    D_k = T_(k-1)^-1 T_k, the last scan's motion again; the error is T_pred^-1 T_(k+1), its
    angle [rad] and translation [m], and the displacement it gives a point at KISS-ICP's
    max_range, |t| + 2 max_range sin(angle/2) [m], the quantity KISS-ICP's adaptive threshold
    is made of (its model deviation).
Only scans while the rig moves count (a scan turning more than MOVING_ROT_RAD or travelling more
than MOVING_TRANS_M, with the one before it): the static start and end would pull every median
to zero.
"""

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kiss  # noqa: E402  (KISS-ICP's per-suite max_range)
import slam  # noqa: E402  (quaternions, TUM reader, run.yaml)

SCAN_RATE_HZ = 10.0      # RS-16 at 600 rpm (docs/rigsim.md "RS-16")
MOVING_ROT_RAD = 0.01    # a scan turning less than this and ...
MOVING_TRANS_M = 0.01    # ... travelling less than this is the rig at rest


def scan_motion(truth, scan_rate_hz=SCAN_RATE_HZ, max_range_m=None):
    """Per-scan rotation [rad], travel [m] and constant-velocity prediction errors (rotation
    [rad], translation [m], displacement at max_range_m [m]) of a truth trajectory, over the
    scans while it moves (see the module's docstring). Arrays, one entry per predicted scan."""
    n = int(np.floor((truth.t[-1] - truth.t[0]) * scan_rate_hz + 1e-9)) + 1
    t = truth.t[0] + np.arange(n) / scan_rate_hz
    p, q = truth.at(t)
    qi = slam.quat_conj(q[:-1])
    # D_k: the motion over scan k, in the frame of its start pose.
    dq = slam.quat_mul(qi, q[1:])
    dp = slam.quat_rotate(qi, p[1:] - p[:-1])
    rot = slam.quat_angle(dq)
    trans = np.linalg.norm(dp, axis=1)
    # E_k = D_(k-1)^-1 D_k: what is left of scan k's motion after predicting it with D_(k-1).
    eq = slam.quat_mul(slam.quat_conj(dq[:-1]), dq[1:])
    ep = slam.quat_rotate(slam.quat_conj(dq[:-1]), dp[1:] - dp[:-1])
    err_rot = slam.quat_angle(eq)
    err_trans = np.linalg.norm(ep, axis=1)
    moving = (rot > MOVING_ROT_RAD) | (trans > MOVING_TRANS_M)
    sel = moving[1:] | moving[:-1]  # the predicted scan or the one it is predicted from moves
    out = {"rotation_rad": rot[1:][sel], "travel_m": trans[1:][sel],
           "cv_error_rad": err_rot[sel], "cv_error_m": err_trans[sel]}
    if max_range_m is not None:
        out["cv_displacement_at_max_range_m"] = (
            err_trans[sel] + 2.0 * max_range_m * np.sin(err_rot[sel] / 2.0))
    return out


def summarize(values):
    v = np.asarray(values, dtype=float)
    if len(v) == 0:
        return {"n": 0}
    return {"n": int(len(v)), "median": float(np.median(v)), "p90": float(np.percentile(v, 90)),
            "max": float(np.max(v))}


def run_motion(run_dir, scan_rate_hz):
    suite = slam.run_suite_name(run_dir)
    max_range_m = kiss.kiss_settings(suite)["max_range_m"]
    m = scan_motion(slam.read_tum(os.path.join(run_dir, "truth.tum")), scan_rate_hz, max_range_m)
    return suite, max_range_m, m


def main(argv=None):
    ap = argparse.ArgumentParser(prog="rigeval motion", description=__doc__.split("\n")[0],
                                 epilog=slam.EXIT_RULE)
    ap.add_argument("runs", nargs="+", help="run folders or folders of runs (rigsim suite)")
    ap.add_argument("--scan-rate-hz", type=float, default=SCAN_RATE_HZ)
    ap.add_argument("--json", action="store_true", help="print the statistics as JSON")
    o = ap.parse_args(sys.argv[1:] if argv is None else argv)
    runs = slam.expand_runs(o.runs)
    keys = ("rotation_rad", "cv_error_rad", "cv_error_m", "cv_displacement_at_max_range_m")
    per_run, pooled = [], {}
    for r in runs:
        suite, max_range_m, m = run_motion(r, o.scan_rate_hz)
        per_run.append({"run": slam.run_key(r), "suite": suite,
                        "kiss_max_range_m": max_range_m,
                        **{k: summarize(m[k]) for k in keys}})
        for k in keys:
            pooled.setdefault(suite, {}).setdefault(k, []).extend(m[k].tolist())
    suites = {s: {k: summarize(v) for k, v in d.items()} for s, d in pooled.items()}
    doc = {"scan_rate_hz": o.scan_rate_hz, "moving_rot_rad": MOVING_ROT_RAD,
           "moving_trans_m": MOVING_TRANS_M, "runs": per_run, "suites": suites}
    if o.json:
        json.dump(doc, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    print("| run | moving scans | rotation per scan median / max [rad] | CV error median / p90 / "
          "max [rad] | CV error median [m] | CV displacement at KISS max_range median / p90 [m] |")
    print("|---|---|---|---|---|---|")
    rows = [(e["run"], e) for e in per_run] + [(f"**{s} (all)**", d) for s, d in suites.items()]
    for name, e in rows:
        r, c, cm, cd = (e[k] for k in keys)
        if r["n"] == 0:
            print(f"| {name} | 0 | - | - | - | - |")
            continue
        print(f"| {name} | {r['n']} | {r['median']:.2f} / {r['max']:.2f} | "
              f"{c['median']:.3f} / {c['p90']:.3f} / {c['max']:.3f} | {cm['median']:.3f} | "
              f"{cd['median']:.2f} / {cd['p90']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
