"""rigeval saave: SAAVE angular-speed error, paper §6.2 (docs/saave-evaluation.md).

usage: rigeval saave RUNS... [--json] [--quick] [--figures DIR] [--plot-run NAME]
                             [--binary PATH]

The numbers come from rigeval_saave (C++, the rigsaave tool's own code, reading run.lcm and
truth_omega.csv); this module passes its table or JSON through and, with --figures, draws from
its --dump files:
  DIR/saave_fig10_rate.png       one run's saturated axis: MTi-30, VN-100, truth, SAAVE ±3σ,
                                 saturation shaded (paper Fig. 10 left)
  DIR/saave_fig10_errors.png     error distributions without / with SAAVE over all saturated
                                 samples, VN-100 and true reference (paper Fig. 10 right)
  DIR/saave_variants.png         median error per variant (options a-d, both variances)
  DIR/saave_com_sensitivity.png  median error against the centre-of-mass error
--binary: rigeval_saave (default: build/tools/rigeval/rigeval_saave beside this repository,
or $RIGEVAL_SAAVE). Exit status: rigeval_saave's; 1 also when it is not built.
"""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))


EXIT_RULE = "Exit status: 0 ok (a degraded run too), 1 failure, 2 usage or bad input."  # util/exit_codes.hpp


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="rigeval saave", description=__doc__, epilog=EXIT_RULE,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", metavar="RUNS",
                    help="run folders or folders of runs (rigsim ... --lcm)")
    ap.add_argument("--json", action="store_true", help="print the result as one JSON object")
    ap.add_argument("--quick", action="store_true", help="the paper's set-up only")
    ap.add_argument("--figures", metavar="DIR", help="draw the figures into DIR")
    ap.add_argument("--plot-run", metavar="NAME", help="the run of Fig. 10 left")
    ap.add_argument("--binary", metavar="PATH", default=os.environ.get(
        "RIGEVAL_SAAVE", os.path.join(REPO, "build", "tools", "rigeval", "rigeval_saave")),
        help="rigeval_saave (default: build/tools/rigeval/rigeval_saave, or $RIGEVAL_SAAVE)")
    return ap.parse_args(argv)


def _read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _num(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return float("nan")
    return v


def figures(dump, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    os.makedirs(out, exist_ok=True)
    paths = []

    # Fig. 10 left: the axis that saturates most in the plotted run, around its episodes.
    series = _read_csv(os.path.join(dump, "series.csv"))
    run_name = open(os.path.join(dump, "series_run.txt")).read().strip()
    if series:
        col = {k: np.array([_num(r[k]) for r in series]) for k in series[0]}
        t = col["t_s"]
        counts = [col["sat_" + a].sum() for a in "xyz"]
        ax_name = "xyz"[int(np.argmax(counts))]
        sat = col["sat_" + ax_name] > 0
        if sat.any():
            idx = np.where(sat)[0]
            lo, hi = t[idx[0]] - 0.4, t[idx[-1]] + 0.4
        else:
            lo, hi = t[0], t[-1]
        w = (t >= lo) & (t <= hi)
        fig, axp = plt.subplots(figsize=(8, 4))
        mean, sig = col["saave_" + ax_name], col["sigma_" + ax_name]
        axp.fill_between(t[w], (mean - 3 * sig)[w], (mean + 3 * sig)[w], color="tab:purple",
                         alpha=0.25, lw=0, label="SAAVE ±3σ")
        axp.plot(t[w], mean[w], color="tab:purple", lw=1.5, label="SAAVE (MTi-30)")
        axp.plot(t[w], col["gyro_" + ax_name][w], "--", color="tab:blue", lw=1.2,
                 label="MTi-30 gyro")
        axp.plot(t[w], col["vn_" + ax_name][w], "--", color="tab:orange", lw=1.2,
                 label="VN-100 (in the MTi-30 frame)")
        axp.plot(t[w], col["truth_" + ax_name][w], ":", color="black", lw=1.0, label="true rate")
        # Saturation shading, one span per episode.
        start = None
        for i in np.where(w)[0]:
            if sat[i] and start is None:
                start = t[i]
            if not sat[i] and start is not None:
                axp.axvspan(start, t[i], color="0.85", zorder=0)
                start = None
        if start is not None:
            axp.axvspan(start, t[np.where(w)[0][-1]], color="0.85", zorder=0)
        axp.set_xlabel("time since the first sample [s]")
        axp.set_ylabel(f"ω_{ax_name} (MTi-30 frame) [rad/s]")
        axp.set_title(f"{run_name}: the saturated axis (grey: saturation)")
        axp.legend(loc="best", fontsize=8)
        fig.tight_layout()
        p = os.path.join(out, "saave_fig10_rate.png")
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)

    # Fig. 10 right: the two error distributions.
    rows = _read_csv(os.path.join(dump, "errors.csv"))
    fig, axes = plt.subplots(1, 2, figsize=(9, 4), sharey=True)
    for axp, ref, name in ((axes[0], "vn", "VN-100"), (axes[1], "truth", "true rate")):
        without = np.array([_num(r["err_without_" + ref]) for r in rows])
        with_ = np.array([_num(r["err_with_" + ref]) for r in rows])
        ok = np.isfinite(without) & np.isfinite(with_)
        if ok.any():
            axp.boxplot([without[ok], with_[ok]], showfliers=True, widths=0.5,
                        flierprops={"markersize": 2})
            axp.set_xticks([1, 2], ["without SAAVE", "with SAAVE"])
            med_w, med_s = np.median(without[ok]), np.median(with_[ok])
            axp.set_title(f"reference: {name}\nmedian {med_w:.3f} → {med_s:.3f} rad/s "
                          f"({100 * (1 - med_s / med_w):.1f} %)" if med_w > 0 else name,
                          fontsize=9)
        axp.set_yscale("symlog", linthresh=0.1)
        axp.grid(alpha=0.3)
    axes[0].set_ylabel("| |ω| − |ω_ref| | over saturated samples [rad/s]")
    fig.tight_layout()
    p = os.path.join(out, "saave_fig10_errors.png")
    fig.savefig(p, dpi=120)
    plt.close(fig)
    paths.append(p)

    variants = _read_csv(os.path.join(dump, "variants.csv"))
    if len(variants) > 1:
        fig, axp = plt.subplots(figsize=(9, 4))
        names = [v["variant"] for v in variants]
        x = np.arange(len(names))
        axp.bar(x - 0.2, [_num(v["vn_with"]) for v in variants], 0.4, label="vs VN-100")
        axp.bar(x + 0.2, [_num(v["truth_with"]) for v in variants], 0.4, label="vs true rate")
        axp.axhline(_num(variants[0]["vn_without"]), color="tab:blue", ls="--", lw=1,
                    label="without SAAVE (vs VN-100)")
        axp.set_xticks(x, names, rotation=35, ha="right", fontsize=8)
        axp.set_ylabel("median speed error, saturated [rad/s]")
        axp.legend(fontsize=8)
        fig.tight_layout()
        p = os.path.join(out, "saave_variants.png")
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)

    com = _read_csv(os.path.join(dump, "com.csv"))
    if com:
        summary = json.load(open(os.path.join(dump, "summary.json")))
        base = summary["vn100"]["median_error_with_radps"]
        without = summary["vn100"]["median_error_without_radps"]
        fig, axp = plt.subplots(figsize=(6, 4))
        for a, c in zip("xyz", ("tab:red", "tab:green", "tab:blue")):
            pts = sorted([(_num(r["shift_m"]), _num(r["vn_with"])) for r in com if r["axis"] == a])
            pts.append((0.0, base))
            pts.sort()
            axp.plot([100 * s for s, _ in pts], [e for _, e in pts], "o-", color=c,
                     label=f"COM moved along {a}")
        if without is not None:
            axp.axhline(without, color="0.4", ls="--", lw=1, label="without SAAVE")
        axp.set_xlabel("centre-of-mass error [cm]")
        axp.set_ylabel("median speed error vs VN-100 [rad/s]")
        axp.legend(fontsize=8)
        axp.grid(alpha=0.3)
        fig.tight_layout()
        p = os.path.join(out, "saave_com_sensitivity.png")
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)
    return paths


def main(argv):
    o = parse_args(argv)
    binary, fig_dir = o.binary, o.figures
    argv = list(o.runs) + (["--json"] if o.json else []) + (["--quick"] if o.quick else [])
    if o.plot_run is not None:
        argv += ["--plot-run", o.plot_run]
    if not os.path.exists(binary):
        print(f"rigeval saave: {binary} is not built (cmake --build build --target rigeval_saave)",
              file=sys.stderr)
        return 1
    dump = None
    if fig_dir is not None:
        dump = tempfile.mkdtemp(prefix="rigeval_saave_")
        argv = argv + ["--dump", dump]
    try:
        rc = subprocess.call([binary] + argv)
        if rc == 0 and fig_dir is not None:
            for p in figures(dump, fig_dir):
                print(f"rigeval saave: wrote {p}", file=sys.stderr)
        return rc
    finally:
        if dump is not None:
            shutil.rmtree(dump, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
