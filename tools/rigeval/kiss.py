#!/usr/bin/python3
"""KISS-ICP (pip package kiss-icp, run in its own venv) on the scans dumped by rigeval_scans:
the peer odometry of paper §6.1 in `rigeval slam` (docs/slam-evaluation.md "KISS-ICP").

usage: kiss.py SCANS.bin OUTDIR [--suite tigs|hrmc] [--max-range-m M]
       ->  OUTDIR/trajectory.tum, OUTDIR/map.pcd, OUTDIR/summary.json (with the settings used)

Each scan goes to KissICP.register_frame(points, per-point times) with deskewing on; KISS-ICP
deskews to the frame of the scan's latest point (checked: a point of the scan's first instant
moves by the whole predicted motion), so each pose is T_map_lidar at that time.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import slam  # noqa: E402  (the TUM and PCD writers, the density filter)

# KISS-ICP's ranges per scene, set by its own rules (docs/slam-evaluation.md "KISS-ICP"):
# max_range is the farthest surface worth registering in that scene and the voxel follows from
# it (max_range/100, KISS-ICP's rule), so a 50 m setting in a 16 m room only coarsens the voxel
# and widens the adaptive threshold (it scales with max_range). min_range drops anything the
# cage could return: it must exceed the farthest cage point from the lidar.
#   suite -> (min_range_m, max_range_m)
RANGES_BY_SUITE_M = {
    # Box cage, half 0.3 m, lidar 0.05 m above its centre: farthest bar corner 0.55 m. The hill's
    # returns reach ~65 m, and scene.pcd covers 80 m around the path (tools/rigsim/run.cpp).
    "tigs": (0.6, 80.0),
    # Sphere cage, radius 0.36 m: 0.41 m from the lidar. Room 16 x 16 x 8 m, the rig within
    # 4 m of its centre: the farthest corner is sqrt(12^2 + 12^2 + 8^2) = 18.8 m away.
    "hrmc": (0.5, 20.0),
}
DEFAULT_RANGES_M = (0.6, 50.0)  # unknown suite: the tigs cage, and a range past both scenes
MAP_VOXEL_M = 0.15  # the accumulated map is thinned as it grows (same as the density filter)


def kiss_settings(suite, max_range_m=None):
    """min_range, max_range and voxel [m] of a suite (an explicit max_range_m overrides it, the
    voxel still following KISS-ICP's max_range/100 rule)."""
    min_m, max_m = RANGES_BY_SUITE_M.get(suite, DEFAULT_RANGES_M)
    if max_range_m is not None:
        max_m = float(max_range_m)
    return {"suite": suite, "min_range_m": min_m, "max_range_m": max_m,
            "voxel_m": max_m / 100.0}


def read_scans(path):
    with open(path, "rb") as f:
        if f.read(8) != b"RGSCANS1":
            raise SystemExit(f"kiss.py: {path}: not a rigeval_scans file")
        while True:
            head = f.read(16)
            if len(head) < 16:
                return
            index, n = np.frombuffer(head, dtype="<u8")
            rows = np.frombuffer(f.read(int(n) * 32), dtype="<f8").reshape(-1, 4)
            yield int(index), rows


def main(argv):
    ap = argparse.ArgumentParser(prog="kiss.py", description=__doc__,
                                 epilog="Exit status: 0 ok (a degraded run too), 1 failure, 2 usage or bad input.",
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scans", metavar="SCANS.bin", help="rigeval_scans output")
    ap.add_argument("outdir", metavar="OUTDIR")
    ap.add_argument("--suite", default="unknown",
                    help="the run's suite (run.yaml suite:), which sets the ranges: "
                    + ", ".join(f"{k} {v[0]}-{v[1]} m" for k, v in RANGES_BY_SUITE_M.items()))
    ap.add_argument("--max-range-m", type=float, default=None,
                    help="override the suite's max_range (the voxel follows: max_range/100)")
    o = ap.parse_args(argv)
    argv = [o.scans, o.outdir]
    settings = kiss_settings(o.suite, o.max_range_m)
    from kiss_icp.config import load_config
    from kiss_icp.kiss_icp import KissICP
    cfg = load_config(None)
    cfg.data.deskew = True
    cfg.data.min_range = settings["min_range_m"]
    cfg.data.max_range = settings["max_range_m"]
    cfg.mapping.voxel_size = settings["voxel_m"]
    cfg.registration.max_num_threads = 1
    odo = KissICP(cfg)
    t, p, q, chunks = [], [], [], []
    t0 = time.monotonic()
    for _, rows in read_scans(argv[0]):
        if len(rows) < 100:
            continue
        stamps = rows[:, 3] - rows[0, 3]
        frame, _ = odo.register_frame(np.ascontiguousarray(rows[:, :3]), stamps)
        pose = odo.last_pose
        t.append(float(np.max(rows[:, 3])))
        p.append(pose[:3, 3].copy())
        q.append(matrix_to_quat(pose[:3, :3]))
        world = frame @ pose[:3, :3].T + pose[:3, 3]
        chunks.append(slam.voxel_filter(world, MAP_VOXEL_M))
    wall = time.monotonic() - t0
    os.makedirs(argv[1], exist_ok=True)
    slam.write_tum(os.path.join(argv[1], "trajectory.tum"), slam.Trajectory(t, p, q))
    if chunks:
        slam.write_pcd(os.path.join(argv[1], "map.pcd"),
                       slam.voxel_filter(np.concatenate(chunks), MAP_VOXEL_M))
    finite = bool(np.all(np.isfinite(np.array(p)))) if p else False
    with open(os.path.join(argv[1], "summary.json"), "w") as f:
        json.dump({"totals": {"ok": finite and len(t) > 1, "scans_processed": len(t),
                              "scans_failed": 0, "wall_s": wall,
                              "real_time_factor": (t[-1] - t[0]) / wall if len(t) > 1 else 0.0},
                   "kiss": settings}, f)
    return 0


def matrix_to_quat(R):
    """x y z w of a rotation matrix (Shepperd's branch on the largest diagonal term)."""
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        return np.array([(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s,
                         (R[1, 0] - R[0, 1]) / s, 0.25 * s])
    i = int(np.argmax(np.diag(R)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
    v = np.zeros(4)
    v[i] = 0.25 * s
    v[j] = (R[j, i] + R[i, j]) / s
    v[k] = (R[k, i] + R[i, k]) / s
    v[3] = (R[k, j] - R[j, k]) / s
    return v


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
