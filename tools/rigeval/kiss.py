#!/usr/bin/python3
"""KISS-ICP (pip package kiss-icp, run in its own venv) on the scans dumped by rigeval_scans:
the peer odometry of paper §6.1 in `rigeval slam` (docs/slam-evaluation.md "KISS-ICP").

usage: kiss.py SCANS.bin OUTDIR   ->  OUTDIR/trajectory.tum, OUTDIR/map.pcd, OUTDIR/summary.json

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

MIN_RANGE_M = 0.6   # drops the cage: its farthest bar is 0.55 m from the lidar (rigsim rigs)
MAX_RANGE_M = 50.0  # the scenes reach ~30 m; KISS-ICP derives its voxel (max_range/100) from it
MAP_VOXEL_M = 0.15  # the accumulated map is thinned as it grows (same as the density filter)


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
                                 epilog="Exit status: 0 ok, 1 failure, 2 usage or bad input.",
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scans", metavar="SCANS.bin", help="rigeval_scans output")
    ap.add_argument("outdir", metavar="OUTDIR")
    o = ap.parse_args(argv)
    argv = [o.scans, o.outdir]
    from kiss_icp.config import load_config
    from kiss_icp.kiss_icp import KissICP
    cfg = load_config(None)
    cfg.data.deskew = True
    cfg.data.min_range = MIN_RANGE_M
    cfg.data.max_range = MAX_RANGE_M
    cfg.mapping.voxel_size = MAX_RANGE_M / 100.0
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
                              "real_time_factor": (t[-1] - t[0]) / wall if len(t) > 1 else 0.0}}, f)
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
