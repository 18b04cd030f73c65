#!/usr/bin/python3
"""Damaged logs cost what was damaged (docs/rigmap.md "Bad input"): a rigsim tigs log
(rigd's replay of the run, so its IMU messages carry their real frames), then seeded
corruptions of 200 random bytes each (a worn card, a cut cable), through rigsaave and rigmap.

    python3 test/tools/corruption_test.py BUILD_DIR [--seeds N] [--keep DIR]

Asserted for every seed:
  - rigsaave smooths every MTi-30 sample whose event no damaged byte touched (the property of
    the issue: k damaged events cost those events and at most 2 samples of the same channel
    around each), and the run says degraded when it dropped one;
  - rigmap maps as many scans as on the whole log, none failed, over the same span of data
    (within 0.1 s), and uses every untouched MTi-30 sample but at most 2 around each touched
    one (imu_samples less imu_damaged, the far times and the seq gaps).
Exit 0 when every check holds, 1 otherwise.
"""
import argparse
import bisect
import json
import os
import random
import shutil
import struct
import subprocess
import sys
import tempfile

FAILED = []


def check(ok, what):
    print(("  ok    " if ok else "  FAIL  ") + what)
    if not ok:
        FAILED.append(what)


def events(data):
    """(offset, end, channel) of each event of an intact LCM log."""
    out, p = [], 0
    while p + 28 <= len(data):
        _, _, _, clen, dlen = struct.unpack(">IqqII", data[p:p + 28])
        out.append((p, p + 28 + clen + dlen, data[p + 28:p + 28 + clen].decode()))
        p += 28 + clen + dlen
    return out


def corrupt(data, seed, starts):
    """200 random bytes overwritten; the events they fell in."""
    b, rng, touched = bytearray(data), random.Random(seed), set()
    for _ in range(200):
        q, v = rng.randrange(len(b)), rng.randrange(256)
        if b[q] != v:
            b[q] = v
            touched.add(bisect.bisect_right(starts, q) - 1)
    return bytes(b), touched


def saave_rows(d):
    with open(os.path.join(d, "saave.csv")) as f:
        next(f)
        return [int(line.split(",", 1)[0]) for line in f]


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    return r.returncode, r.stderr


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--keep", help="work folder (kept)")
    a = ap.parse_args()
    rigsim = os.path.join(a.build, "tools", "rigsim", "rigsim")
    rigsaave = os.path.join(a.build, "tools", "rigsaave", "rigsaave")
    rigmap = os.path.join(a.build, "host", "app", "rigmap")
    work = a.keep or tempfile.mkdtemp(prefix="tumble_corruption_")
    os.makedirs(work, exist_ok=True)
    try:
        run_dir = os.path.join(work, "run")
        rc, err = run([rigsim, "tigs", "--seed", "92", "--lcm", "--out", run_dir])
        check(rc == 0, "rigsim tigs --seed 92 --lcm" + ("" if rc == 0 else ": " + err))
        log = open(os.path.join(run_dir, "run.lcm"), "rb").read()
        ev = events(log)
        starts = [e[0] for e in ev]
        mti = [i for i, e in enumerate(ev) if e[2] == "IMU_MTI30"]
        rc, err = run([rigsaave, os.path.join(run_dir, "run.lcm"), "--out", os.path.join(work, "s0")])
        clean_rows = saave_rows(os.path.join(work, "s0"))
        check(rc == 0 and len(clean_rows) == len(mti), "rigsaave on the whole log: a row per sample")
        rc, err = run([rigmap, os.path.join(run_dir, "run.lcm"), "--out", os.path.join(work, "m0"),
                       "--quiet"])
        clean = json.load(open(os.path.join(work, "m0", "summary.json")))["totals"]
        for seed in range(a.seeds):
            bad, touched = corrupt(log, 1000 + seed, starts)
            path = os.path.join(work, "bad.lcm")
            open(path, "wb").write(bad)
            tm = [k for k, i in enumerate(mti) if i in touched]
            near = {k + d for k in tm for d in (-2, -1, 0, 1, 2)}
            rc, err = run([rigsaave, path, "--out", os.path.join(work, "s")])
            got = set(saave_rows(os.path.join(work, "s")))
            lost = [k for k in range(len(mti)) if k not in near and clean_rows[k] not in got]
            check(rc == 0 and not lost,
                  f"seed {seed}: rigsaave kept every untouched sample ({len(tm)} touched, "
                  f"{len(mti) - len(got)} dropped, untouched lost: {lost[:5]})")
            if len(got) < len(mti):
                check("degraded" in err, f"seed {seed}: rigsaave says degraded")
            rc, err = run([rigmap, path, "--out", os.path.join(work, "m"), "--quiet"])
            t = json.load(open(os.path.join(work, "m", "summary.json")))["totals"]
            used = t["imu_samples"] - t["imu_damaged"]
            check(rc == 0 and t["scans_processed"] == clean["scans_processed"] and
                  t["scans_failed"] <= clean["scans_failed"],
                  f"seed {seed}: rigmap {t['scans_processed']} scans, {t['scans_failed']} failed "
                  f"(whole log: {clean['scans_processed']}, {clean['scans_failed']})")
            check(abs(t["data_s"] - clean["data_s"]) < 0.1,
                  f"seed {seed}: rigmap data_s {t['data_s']:.3f} s (whole log {clean['data_s']:.3f})")
            check(used >= len(mti) - len(near & set(range(len(mti)))),
                  f"seed {seed}: rigmap took {used} MTi-30 samples of {len(mti)} "
                  f"({len(tm)} touched)")
    finally:
        if not a.keep:
            shutil.rmtree(work, ignore_errors=True)
    print(f"corruption_test: {len(FAILED)} failed")
    return 1 if FAILED else 0


if __name__ == "__main__":
    sys.exit(main())
