#!/usr/bin/python3
"""rigeval slam: the SLAM evaluation of paper §6.3-6.5 (docs/slam-evaluation.md).

Runs rigmap (and optionally KISS-ICP) on simulated run folders, then measures
  * the localization error of the start-to-end transform (Figs. 11, 16),
  * the map overlap within 0.25 m of the true scene and the mapping failures (§6.3),
  * the linear and angular speed errors at scan boundaries (Fig. 15) and along the run
    at 100 Hz (Figs. 13, 14),
and writes a table beside the paper's numbers, PNG figures and a JSON file.

Poses are lidar-frame poses: truth.tum is T_world_lidar, trajectory.tum is T_map_lidar, both
on CLOCK_MONOTONIC seconds. Quaternions are stored x y z w as in the TUM format.
"""

import argparse
import concurrent.futures
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))

# The evaluation's constants (docs/slam-evaluation.md "Definitions").
OVERLAP_THRESHOLD_M = 0.25   # paper §6.3 (Chung et al. used 1 m at DARPA SubT scale)
FAILURE_OUTLIER_FRACTION = 0.15  # paper §6.3
DENSITY_VOXEL_M = 0.15       # density filter on the map before measuring (rigmap's own voxel)
ALONG_RUN_RATE_HZ = 100.0    # docs/design.md "speed error along the run at >= 100 Hz"
LARGE_LINEAR_ERROR_MPS = 3.0  # paper §6.4, Fig. 14
REPEATED_TIME_S = 1e-9      # times closer than this are one instant (printed with 1 ns)
SCENE_MARGIN_M = 1.0         # a map point this close to the scene's coverage edge is "covered"
# Every map point is judged; one with no scene point within the threshold is an outlier,
# including points beyond scene.pcd's coverage (rigsim samples the surfaces within 30 m tigs /
# 25 m hrmc of the path; judging those points against the surfaces out to the lidar's 150 m
# would need a bigger scene.pcd from rigsim). docs/slam-evaluation.md "Definitions".
OVERLAP_RULE = "all points; beyond the scene's coverage = outlier"

# config name -> (rigmap arguments, label as in the paper)
CONFIGS = {
    "icp": (["--registration", "icp", "--saave", "off"], "ICP-SLAM"),
    "saave-icp": (["--registration", "icp", "--saave", "on"], "SAAVE-ICP-SLAM"),
    "saave-stretch": (["--registration", "stretch", "--saave", "on"], "SAAVE-Stretch-SLAM"),
    "kiss": (None, "KISS-ICP"),
}
DEFAULT_CONFIGS = ["icp", "saave-icp", "saave-stretch", "kiss"]

# Paper §6.1, §6.3-6.4, per suite: localization and maps on TIGS, speeds at boundaries on HRMC.
PAPER = {
    "tigs": {
        "icp": {"overlap_mean": 0.772, "failures": "12/32"},
        "saave-icp": {"overlap_mean": 0.921, "failures": "0/32"},
        "kiss": {"failures": "32/32 (diverged)"},
        "point-lio": {"overlap_mean": 0.713, "failures": "19/32"},
    },
    "hrmc": {
        "saave-icp": {"boundary_linear_median_mps": 4.51, "boundary_angular_median_radps": 1.80},
        "saave-stretch": {"boundary_linear_median_mps": 0.24,
                          "boundary_angular_median_radps": 0.10},
    },
}


# ---------------------------------------------------------------------------------------------
# Quaternions (x y z w, vectorised over the leading axis)

def quat_normalize(q):
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_conj(q):
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


def quat_mul(a, b):
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def quat_angle(q):
    """Rotation angle in [0, pi] of unit quaternions."""
    v = np.linalg.norm(q[..., :3], axis=-1)
    return 2.0 * np.arctan2(v, np.abs(q[..., 3]))


def quat_to_matrix(q):
    x, y, z, w = np.moveaxis(quat_normalize(q), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def quat_rotate(q, v):
    return np.einsum("...ij,...j->...i", quat_to_matrix(q), v)


def quat_from_axis_angle(axis, angle_rad):
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([axis * math.sin(angle_rad / 2.0), [math.cos(angle_rad / 2.0)]])


def slerp(qa, qb, s):
    """Shortest-path interpolation, s in [0, 1] per row."""
    d = np.sum(qa * qb, axis=-1)
    qb = np.where(d[..., None] < 0.0, -qb, qb)
    d = np.abs(d)
    theta = np.arccos(np.clip(d, -1.0, 1.0))
    sin_t = np.sin(theta)
    small = sin_t < 1e-9
    safe = np.where(small, 1.0, sin_t)
    wa = np.where(small, 1.0 - s, np.sin((1.0 - s) * theta) / safe)
    wb = np.where(small, s, np.sin(s * theta) / safe)
    return quat_normalize(wa[..., None] * qa + wb[..., None] * qb)


# ---------------------------------------------------------------------------------------------
# Trajectories

class Trajectory:
    """Poses T_frame_lidar at times t (s): p (N, 3) and q (N, 4, x y z w)."""

    def __init__(self, t, p, q):
        self.t = np.asarray(t, dtype=float)
        self.p = np.asarray(p, dtype=float).reshape(-1, 3)
        self.q = quat_normalize(np.asarray(q, dtype=float).reshape(-1, 4))

    def __len__(self):
        return len(self.t)

    def dedupe(self):
        """One pose per time: at a repeated time (a scan boundary in trajectory.tum: the previous
        scan's last state, then the new scan's first) the LAST pose is kept, the scan's start
        pose, so a jump at the boundary shows in the interval that ends there."""
        step = np.diff(self.t)
        if np.any(step < -REPEATED_TIME_S):
            raise ValueError("trajectory times go backwards")
        keep = np.ones(len(self.t), dtype=bool)
        keep[:-1] = step > REPEATED_TIME_S
        return Trajectory(self.t[keep], self.p[keep], self.q[keep])

    def at(self, times):
        """Poses at `times` by linear position and slerp rotation between neighbours; times
        outside the span are clamped to its ends."""
        times = np.clip(np.asarray(times, dtype=float), self.t[0], self.t[-1])
        i = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, len(self.t) - 2)
        dt = self.t[i + 1] - self.t[i]
        s = np.where(dt > 0.0, (times - self.t[i]) / np.where(dt > 0.0, dt, 1.0), 0.0)
        p = self.p[i] + s[:, None] * (self.p[i + 1] - self.p[i])
        q = slerp(self.q[i], self.q[i + 1], s)
        return p, q


def read_tum(path):
    data = np.loadtxt(path, comments="#", ndmin=2)
    if data.shape[0] == 0 or data.shape[1] < 8:
        raise ValueError(f"{path}: not a TUM trajectory (t tx ty tz qx qy qz qw)")
    return Trajectory(data[:, 0], data[:, 1:4], data[:, 4:8])


def write_tum(path, traj):
    with open(path, "w") as f:
        for t, p, q in zip(traj.t, traj.p, traj.q):
            f.write("%.9f %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n" % (t, *p, *q))


# ---------------------------------------------------------------------------------------------
# Point clouds

def read_pcd(path):
    """x y z of a PCD v0.7 file (ascii or binary; any further float fields are skipped)."""
    with open(path, "rb") as f:
        header = {}
        while True:
            line = f.readline()
            if not line:
                raise ValueError(f"{path}: PCD header without DATA")
            words = line.decode("ascii", "replace").split()
            if not words or words[0].startswith("#"):
                continue
            header[words[0].upper()] = words[1:]
            if words[0].upper() == "DATA":
                break
        body = f.read()
    fields = header["FIELDS"]
    sizes = [int(s) for s in header["SIZE"]]
    types = header["TYPE"]
    counts = [int(c) for c in header.get("COUNT", ["1"] * len(fields))]
    n = int(header["POINTS"][0])
    mode = header["DATA"][0]
    if mode == "ascii":
        rows = np.loadtxt(body.decode("ascii").splitlines(), ndmin=2) if n else np.zeros((0, 3))
        cols = []
        for name in ("x", "y", "z"):
            cols.append(sum(counts[:fields.index(name)]))
        return rows[:, cols].astype(float)
    if mode != "binary":
        raise ValueError(f"{path}: PCD DATA {mode} is not supported")
    kinds = {("F", 4): "<f4", ("F", 8): "<f8", ("U", 1): "u1", ("U", 2): "<u2", ("U", 4): "<u4",
             ("I", 1): "i1", ("I", 2): "<i2", ("I", 4): "<i4"}
    dtype = np.dtype([(f"{name}_{k}" if c > 1 else name, kinds[(t, s)])
                      for name, s, t, c in zip(fields, sizes, types, counts) for k in range(c)])
    arr = np.frombuffer(body, dtype=dtype, count=n)
    return np.stack([arr["x"], arr["y"], arr["z"]], axis=1).astype(float)


def write_pcd(path, xyz):
    xyz = np.asarray(xyz, dtype="<f4").reshape(-1, 3)
    with open(path, "wb") as f:
        f.write(("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\n"
                 "SIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH %d\nHEIGHT 1\n"
                 "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA binary\n" % (len(xyz), len(xyz)))
                .encode("ascii"))
        f.write(xyz.tobytes())


def voxel_filter(xyz, voxel_m):
    """Density filter: one point per voxel (the first in input order), so every map has the
    same density whatever its scan overlap (paper §6.3)."""
    if len(xyz) == 0:
        return xyz
    keys = np.floor(xyz / voxel_m).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return xyz[np.sort(first)]


# ---------------------------------------------------------------------------------------------
# Metrics

def map_to_world(est, truth):
    """T_world_map that puts the estimate's first pose on the truth's pose at the same time
    (the map frame is the first scan's lidar pose, levelled or not): (q, p)."""
    p_true, q_true = truth.at([est.t[0]])
    q_wm = quat_mul(q_true[0], quat_conj(est.q[0]))
    p_wm = p_true[0] - quat_rotate(q_wm, est.p[0])
    return q_wm, p_wm


def start_end_error(est, truth):
    """Translation [m] and rotation [rad] error of T_start^-1 T_end, estimated vs true, start
    and end being the estimate's first and last poses and the truth taken at the same times."""
    est = est.dedupe()
    p_t, q_t = truth.at([est.t[0], est.t[-1]])

    def relative(p0, q0, p1, q1):
        qi = quat_conj(q0)
        return quat_rotate(qi, p1 - p0), quat_mul(qi, q1)

    dp_e, dq_e = relative(est.p[0], est.q[0], est.p[-1], est.q[-1])
    dp_t, dq_t = relative(p_t[0], q_t[0], p_t[1], q_t[1])
    # E = T_rel_true^-1 T_rel_est: |translation(E)| = |dp_e - dp_t| (a rotation keeps norms).
    trans_m = float(np.linalg.norm(dp_e - dp_t))
    rot_rad = float(quat_angle(quat_mul(quat_conj(dq_t), dq_e)))
    return trans_m, rot_rad


def scene_coverage(scene_xyz, truth):
    """Radius around the true trajectory that the scene covers (rigsim: 30 m tigs, 25 m hrmc),
    measured on the scene itself so the metric needs no suite knowledge."""
    from scipy.spatial import cKDTree
    path = truth.p[:: max(1, len(truth.p) // 2000)]
    d, _ = cKDTree(path).query(scene_xyz[:: max(1, len(scene_xyz) // 200000)])
    return float(np.max(d)), cKDTree(path)


def map_overlap(map_world_xyz, scene_xyz, truth=None, voxel_m=DENSITY_VOXEL_M,
                threshold_m=OVERLAP_THRESHOLD_M):
    """Fraction of ALL (density-filtered) map points within threshold_m of a scene point
    (OVERLAP_RULE): a point beyond the scene's coverage has no true surface near it in
    scene.pcd, so it counts as an outlier rather than being left out; a mapper cannot raise
    its figure by spreading points past the scene. With `truth`, the points beyond the coverage
    (minus SCENE_MARGIN_M) are counted, and the figure of the old rule, those points left out,
    is kept as overlap_covered_only so the change shows."""
    from scipy.spatial import cKDTree
    pts = voxel_filter(np.asarray(map_world_xyz, dtype=float), voxel_m)
    inside = np.ones(len(pts), dtype=bool)
    if truth is not None and len(pts):
        radius, path_tree = scene_coverage(scene_xyz, truth)
        d_path, _ = path_tree.query(pts)
        inside = d_path <= radius - SCENE_MARGIN_M
    beyond = int(np.count_nonzero(~inside))
    res = {"overlap_rule": OVERLAP_RULE, "points": int(len(pts)),
           "points_beyond_coverage": beyond}
    if len(pts) == 0:
        return dict(res, overlap=0.0, outlier_fraction=1.0, failure=True,
                    overlap_covered_only=0.0, failure_covered_only=True)
    d, _ = cKDTree(scene_xyz).query(pts, distance_upper_bound=threshold_m)
    near = np.isfinite(d)
    overlap = int(np.count_nonzero(near)) / len(pts)
    covered = int(np.count_nonzero(inside))
    overlap_covered = int(np.count_nonzero(near & inside)) / covered if covered else 0.0
    res.update(overlap=overlap, outlier_fraction=1.0 - overlap,
               failure=bool(1.0 - overlap > FAILURE_OUTLIER_FRACTION),
               overlap_covered_only=overlap_covered,
               failure_covered_only=bool(1.0 - overlap_covered > FAILURE_OUTLIER_FRACTION))
    return res


def interval_speeds(p_a, q_a, p_b, q_b, dt):
    """Mean linear [m/s] and angular [rad/s] speed over intervals from their end poses."""
    lin = np.linalg.norm(p_b - p_a, axis=-1) / dt
    ang = quat_angle(quat_mul(quat_conj(q_a), q_b)) / dt
    return lin, ang


def speed_errors_over(est_p, est_q, t, truth):
    """Per consecutive pair of (t, pose): |estimated speed - true speed| over the same
    interval, linear and angular, with the true speeds."""
    dt = np.diff(t)
    lin_e, ang_e = interval_speeds(est_p[:-1], est_q[:-1], est_p[1:], est_q[1:], dt)
    p_t, q_t = truth.at(t)
    lin_t, ang_t = interval_speeds(p_t[:-1], q_t[:-1], p_t[1:], q_t[1:], dt)
    return np.abs(lin_e - lin_t), np.abs(ang_e - ang_t), lin_t, ang_t


def boundary_speed_errors(est, scan_start_times, truth):
    """Per scan boundary (every scan start but the first): the larger of the speed errors of the
    two state-to-state intervals that meet at the scan's first state, linear and angular."""
    traj = est.dedupe()
    lin_e, ang_e, _, _ = speed_errors_over(traj.p, traj.q, traj.t, truth)
    lin, ang, times = [], [], []
    for ts in np.asarray(scan_start_times, dtype=float)[1:]:
        k = int(np.argmin(np.abs(traj.t - ts)))
        if abs(traj.t[k] - ts) > 1e-6 or k == 0 or k >= len(traj.t) - 1:
            continue
        lin.append(max(lin_e[k - 1], lin_e[k]))
        ang.append(max(ang_e[k - 1], ang_e[k]))
        times.append(float(ts))
    return np.array(lin), np.array(ang), np.array(times)


def boundary_jumps(est):
    """Discontinuity at each repeated time of the raw trajectory (previous scan's last state,
    then the new scan's first): position [m] and rotation [rad] jump. Unlike the boundary speed
    error it does not depend on how close the neighbouring IMU state is."""
    d = np.diff(est.t)
    k = np.nonzero(np.abs(d) <= REPEATED_TIME_S)[0]
    lin = np.linalg.norm(est.p[k + 1] - est.p[k], axis=1)
    ang = quat_angle(quat_mul(quat_conj(est.q[k]), est.q[k + 1]))
    return lin, ang


def along_run_speed_errors(est, truth, rate_hz=ALONG_RUN_RATE_HZ):
    """Speed errors over a uniform grid at rate_hz across the estimate's span (the estimate
    interpolated on it), so every method gets the same number of samples per second."""
    traj = est.dedupe()
    n = int(math.floor((traj.t[-1] - traj.t[0]) * rate_hz + 1e-9)) + 1
    if n < 2:
        return (np.zeros(0),) * 4
    grid = traj.t[0] + np.arange(n) / rate_hz
    p, q = traj.at(grid)
    return speed_errors_over(p, q, grid, truth)


def binned(x, y, width, x_max=None):
    """Mean and standard deviation of y in bins of x (Fig. 13)."""
    if len(x) == 0:
        return []
    top = x_max if x_max is not None else float(np.max(x))
    out = []
    for lo in np.arange(0.0, top + width, width):
        sel = (x >= lo) & (x < lo + width)
        if np.count_nonzero(sel) >= 3:
            out.append({"speed": float(lo + width / 2), "mean": float(np.mean(y[sel])),
                        "std": float(np.std(y[sel])), "n": int(np.count_nonzero(sel))})
    return out


# ---------------------------------------------------------------------------------------------
# One run, one config

def read_run_yaml(run_dir):
    """A rigsim run folder's run.yaml (docs/rigsim.md) as a dict; empty when missing or not
    YAML."""
    try:
        with open(os.path.join(run_dir, "run.yaml")) as f:
            doc = yaml.safe_load(f)
    except (OSError, yaml.YAMLError):
        return {}
    return doc if isinstance(doc, dict) else {}


def run_suite_name(run_dir):
    return str(read_run_yaml(run_dir).get("suite", "unknown"))


def no_map():
    """The map result of a run whose mapper wrote no usable map: a failure with 0 % overlap."""
    return {"overlap_rule": OVERLAP_RULE, "overlap": 0.0, "overlap_covered_only": 0.0,
            "outlier_fraction": 1.0, "failure": True, "failure_covered_only": True, "points": 0,
            "points_beyond_coverage": 0}


def evaluate_output(run_dir, out_dir, scene=None, along_samples=True):
    """Metrics of one mapper output folder (trajectory.tum, scans.tum, map.pcd) against the
    run's truth.tum and scene.pcd."""
    res = {"ok": False}
    traj_path = os.path.join(out_dir, "trajectory.tum")
    if not os.path.exists(traj_path) or os.path.getsize(traj_path) == 0:
        res["reason"] = "no trajectory"
        res["map"] = no_map()
        return res
    truth = read_tum(os.path.join(run_dir, "truth.tum"))
    est = read_tum(traj_path)
    if not (np.all(np.isfinite(est.p)) and np.all(np.isfinite(est.q))):
        res["reason"] = "diverged (non-finite poses)"
        res["map"] = no_map()
        return res
    trans, rot = start_end_error(est, truth)
    res.update(ok=True, start_end_translation_m=trans, start_end_rotation_rad=rot,
               t_start_s=float(est.t[0]), t_end_s=float(est.t[-1]))
    map_path = os.path.join(out_dir, "map.pcd")
    if os.path.exists(map_path):
        if scene is None:
            scene = read_pcd(os.path.join(run_dir, "scene.pcd"))
        q_wm, p_wm = map_to_world(est.dedupe(), truth)
        xyz = read_pcd(map_path)
        world = quat_rotate(np.broadcast_to(q_wm, (len(xyz), 4)), xyz) + p_wm
        res["map"] = map_overlap(world, scene, truth)
    else:
        res["map"] = no_map()
    scans_path = os.path.join(out_dir, "scans.tum")
    if os.path.exists(scans_path) and os.path.getsize(scans_path) > 0:
        starts = read_tum(scans_path).t
        lin, ang, _ = boundary_speed_errors(est, starts, truth)
        jl, ja = boundary_jumps(est)
        res["boundary"] = {"linear_mps": lin.tolist(), "angular_radps": ang.tolist(),
                           "jump_m": jl.tolist(), "jump_rad": ja.tolist()}
    lin_e, ang_e, lin_t, ang_t = along_run_speed_errors(est, truth)
    res["along_run"] = {
        "linear_error_median_mps": float(np.median(lin_e)) if len(lin_e) else None,
        "angular_error_median_radps": float(np.median(ang_e)) if len(ang_e) else None,
        "linear_errors_above_3mps": int(np.count_nonzero(lin_e > LARGE_LINEAR_ERROR_MPS)),
        "samples": int(len(lin_e)),
    }
    if along_samples:
        res["along_run"].update(linear_error_mps=lin_e.tolist(), angular_error_radps=ang_e.tolist(),
                                true_linear_mps=lin_t.tolist(), true_angular_radps=ang_t.tolist())
    summ = os.path.join(out_dir, "summary.json")
    if os.path.exists(summ):
        try:
            with open(summ) as f:
                doc = json.load(f)
            tot = doc.get("totals", {})
            res["mapper"] = {k: tot.get(k) for k in ("ok", "scans_processed", "scans_failed",
                                                     "real_time_factor", "wall_s")}
            if "kiss" in doc:  # KISS-ICP's ranges and voxel for this run (kiss.py)
                res["kiss_settings"] = doc["kiss"]
        except (OSError, ValueError):
            pass
    return res


# ---------------------------------------------------------------------------------------------
# Running the mappers

def default_binary(*parts):
    return os.path.join(REPO, "build", *parts)


def run_rigmap(rigmap, run_dir, out_dir, args):
    """rigmap on run.lcm unless out_dir already holds its finished output."""
    if os.path.exists(os.path.join(out_dir, "summary.json")):
        return "reused"
    log = os.path.join(run_dir, "run.lcm")
    if not os.path.exists(log):
        raise FileNotFoundError(f"{log}: missing (make the run with rigsim --lcm)")
    tmp = out_dir + ".partial"
    shutil.rmtree(tmp, ignore_errors=True)
    r = subprocess.run([rigmap, log, "--out", tmp, "--quiet", *args],
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    os.makedirs(tmp, exist_ok=True)
    with open(os.path.join(tmp, "rigmap.stderr"), "w") as f:
        f.write(r.stderr)
    # A folder without summary.json is an interrupted earlier attempt: replace it.
    shutil.rmtree(out_dir, ignore_errors=True)
    os.replace(tmp, out_dir)
    return f"ran (exit {r.returncode})"


def run_kiss(opts, run_dir, out_dir):
    """KISS-ICP (pip kiss-icp, in its own venv) on the run's scans with per-point times."""
    if os.path.exists(os.path.join(out_dir, "trajectory.tum")):
        return "reused"
    py = opts.kiss_python
    dumper = opts.scan_dumper
    if not (py and os.path.exists(py)):
        raise RuntimeError("KISS-ICP venv missing (tools/rigeval/setup-kiss makes it)")
    if not (dumper and os.path.exists(dumper)):
        raise RuntimeError("rigeval_scans (the scan dumper) is not built")
    tmp = out_dir + ".partial"
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    scans = os.path.join(tmp, "scans.bin")
    subprocess.run([dumper, os.path.join(run_dir, "run.lcm"), scans], check=True,
                   stdout=subprocess.DEVNULL)
    # The run's suite sets KISS-ICP's ranges and voxel (kiss.py RANGES_BY_SUITE_M).
    r = subprocess.run([py, os.path.join(HERE, "kiss.py"), scans, tmp,
                        "--suite", run_suite_name(run_dir)],
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    with open(os.path.join(tmp, "kiss.stderr"), "w") as f:
        f.write(r.stderr)
    os.remove(scans)
    shutil.rmtree(out_dir, ignore_errors=True)
    os.replace(tmp, out_dir)
    return f"ran (exit {r.returncode})"


def run_key(run_dir):
    """parent/run (e.g. tigs/run_000): rigsim names every suite's runs run_000 ..., so the run
    folder's name alone would mix suites up."""
    path = os.path.normpath(os.path.abspath(run_dir))
    return os.path.join(os.path.basename(os.path.dirname(path)), os.path.basename(path))


def map_one(opts, run_dir, config):
    out_dir = os.path.join(opts.out, run_key(run_dir), config)
    os.makedirs(os.path.dirname(out_dir), exist_ok=True)
    done = os.path.join(out_dir, "trajectory.tum" if config == "kiss" else "summary.json")
    if opts.no_run and not os.path.exists(done):
        return run_dir, config, out_dir, "skipped", "not mapped (--no-run)"
    try:
        if config == "kiss":
            how = run_kiss(opts, run_dir, out_dir)
        else:
            how = run_rigmap(opts.rigmap, run_dir, out_dir, CONFIGS[config][0])
        return run_dir, config, out_dir, how, None
    except (RuntimeError, OSError, subprocess.CalledProcessError) as e:
        return run_dir, config, out_dir, "skipped", str(e)


# ---------------------------------------------------------------------------------------------
# Aggregates, table, figures

def median_or_none(values):
    values = [v for v in values if v is not None]
    return float(np.median(values)) if values else None


def aggregate(per_run, configs):
    """Per suite and config: the paper's summary numbers."""
    out = {}
    for suite in sorted({r["suite"] for r in per_run}):
        runs = [r for r in per_run if r["suite"] == suite]
        out[suite] = {}
        for c in configs:
            res = [r["configs"][c] for r in runs if c in r["configs"] and "skipped" not in r["configs"][c]]
            if not res:
                continue
            ok = [x for x in res if x.get("ok")]
            bl = [v for x in ok for v in x.get("boundary", {}).get("linear_mps", [])]
            ba = [v for x in ok for v in x.get("boundary", {}).get("angular_radps", [])]
            jl = [v for x in ok for v in x.get("boundary", {}).get("jump_m", [])]
            ja = [v for x in ok for v in x.get("boundary", {}).get("jump_rad", [])]
            al = [v for x in ok for v in x["along_run"].get("linear_error_mps", [])]
            aa = [v for x in ok for v in x["along_run"].get("angular_error_radps", [])]
            out[suite][c] = {
                "runs": len(res),
                "mapper_ok": len(ok),
                "start_end_translation_median_m": median_or_none(
                    [x["start_end_translation_m"] for x in ok]),
                "start_end_rotation_median_rad": median_or_none(
                    [x["start_end_rotation_rad"] for x in ok]),
                "overlap_mean": float(np.mean([x["map"]["overlap"] for x in res])),
                # The old rule's figure (points beyond the scene's coverage left out) and the
                # share of points that rule did not judge, so the change can be shown.
                "overlap_covered_only_mean": float(np.mean(
                    [x["map"].get("overlap_covered_only", 0.0) for x in res])),
                "beyond_coverage_fraction": float(
                    sum(x["map"].get("points_beyond_coverage", 0) for x in res)
                    / max(1, sum(x["map"].get("points", 0) for x in res))),
                "failures": int(sum(bool(x["map"]["failure"]) for x in res)),
                "failures_covered_only": int(sum(
                    bool(x["map"].get("failure_covered_only", True)) for x in res)),
                "boundary_linear_median_mps": median_or_none(bl),
                "boundary_angular_median_radps": median_or_none(ba),
                "boundaries": len(bl),
                "boundary_jump_median_m": median_or_none(jl),
                "boundary_jump_median_rad": median_or_none(ja),
                "along_linear_median_mps": median_or_none(al),
                "along_angular_median_radps": median_or_none(aa),
                "along_linear_above_3mps": int(sum(v > LARGE_LINEAR_ERROR_MPS for v in al)),
                "along_samples": len(al),
            }
    return out


def fmt(v, f="%.3f"):
    return "-" if v is None else f % v


def jump_mm(v):
    return fmt(None if v is None else 1e3 * v, "%.1f")


def table_markdown(agg, configs):
    lines = []
    for suite, per in agg.items():
        lines.append(f"### {suite} ({max((a['runs'] for a in per.values()), default=0)} runs)\n")
        lines.append("| method | start-end trans. median [m] | rot. median [rad] | map overlap "
                     "mean (paper) | covered only: overlap / failures, points beyond | failures (paper) | boundary lin. median [m/s] (paper) | "
                     "boundary ang. median [rad/s] (paper) | boundary jump median [mm / mrad] | "
                     "along-run lin. > 3 m/s | along-run lin./ang. median |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|")
        for c in configs:
            if c not in per:
                continue
            a, p = per[c], PAPER.get(suite, {}).get(c, {})
            po = f" ({p['overlap_mean'] * 100:.1f} %)" if "overlap_mean" in p else ""
            pf = f" ({p['failures']})" if "failures" in p else ""
            pbl = f" ({p['boundary_linear_median_mps']})" if "boundary_linear_median_mps" in p else ""
            pba = f" ({p['boundary_angular_median_radps']})" if "boundary_angular_median_radps" in p else ""
            lines.append(
                f"| {CONFIGS[c][1]} | {fmt(a['start_end_translation_median_m'])} | "
                f"{fmt(a['start_end_rotation_median_rad'])} | {a['overlap_mean'] * 100:.1f} %{po} | "
                f"{a['overlap_covered_only_mean'] * 100:.1f} % / {a['failures_covered_only']}, "
                f"{a['beyond_coverage_fraction'] * 100:.1f} % | "
                f"{a['failures']}/{a['runs']}{pf} | {fmt(a['boundary_linear_median_mps'], '%.2f')}{pbl} | "
                f"{fmt(a['boundary_angular_median_radps'], '%.2f')}{pba} | "
                f"{jump_mm(a['boundary_jump_median_m'])} / {jump_mm(a['boundary_jump_median_rad'])} | "
                f"{a['along_linear_above_3mps']}/{a['along_samples']} | "
                f"{fmt(a['along_linear_median_mps'], '%.2f')} / {fmt(a['along_angular_median_radps'], '%.2f')} |")
        lines.append("")
    lines.append(f"Map overlap: {OVERLAP_RULE} (a failure is outliers > "
                 f"{FAILURE_OUTLIER_FRACTION * 100:.0f} %); \"covered only\" leaves out the points "
                 f"beyond the scene's coverage, \"points beyond\" is their share of the map.\n")
    lines.append("Paper (TIGS/HRMC, real data): Point-LIO overlap 71.3 %, 19/32 failures; "
                 "KISS-ICP diverged on all 32 TIGS runs (§6.1).")
    return "\n".join(lines) + "\n"


def figures_data(per_run, configs):
    """What the PNGs show, per suite and config (the --json payload)."""
    fig = {}
    for suite in sorted({r["suite"] for r in per_run}):
        fig[suite] = {}
        for c in configs:
            res = [r["configs"][c] for r in per_run
                   if r["suite"] == suite and c in r["configs"] and r["configs"][c].get("ok")]
            if not res:
                continue
            al = np.array([v for x in res for v in x["along_run"].get("linear_error_mps", [])])
            aa = np.array([v for x in res for v in x["along_run"].get("angular_error_radps", [])])
            ta = np.array([v for x in res for v in x["along_run"].get("true_angular_radps", [])])
            fig[suite][c] = {
                "start_end_translation_m": sorted(x["start_end_translation_m"] for x in res),
                "start_end_rotation_rad": sorted(x["start_end_rotation_rad"] for x in res),
                "overlap": [x["map"]["overlap"] for x in res],
                "overlap_covered_only": [x["map"].get("overlap_covered_only") for x in res],
                "boundary_linear_mps": [v for x in res for v in x.get("boundary", {}).get("linear_mps", [])],
                "boundary_angular_radps": [v for x in res for v in x.get("boundary", {}).get("angular_radps", [])],
                "angular_error_by_speed": binned(ta, aa, 1.0),
                "linear_error_histogram": histogram(al, 0.1, 6.0),
                "linear_errors_above_3mps": int(np.count_nonzero(al > LARGE_LINEAR_ERROR_MPS)),
            }
    return fig


def histogram(x, width, top):
    edges = np.arange(0.0, top + width / 2, width)
    counts, _ = np.histogram(np.clip(x, 0.0, top - 1e-9), bins=edges)
    return {"bin_width": width, "counts": counts.tolist(), "last_bin_holds_above": top}


def plot_figures(fig, fig_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(fig_dir, exist_ok=True)
    written = []
    for suite, per in fig.items():
        if not per:
            continue
        # Figs. 11 / 16: CDFs of the start-to-end errors.
        f, ax = plt.subplots(1, 2, figsize=(10, 4))
        for c, d in per.items():
            for a, key, unit in ((ax[0], "start_end_translation_m", "m"),
                                 (ax[1], "start_end_rotation_rad", "rad")):
                v = np.maximum(d[key], 1e-4)  # log axis: errors span several decades
                a.step(v, np.arange(1, len(v) + 1) / len(v), where="post", label=CONFIGS[c][1])
                a.set_xscale("log")
                a.set_xlabel(f"{key.split('_')[2]} error [{unit}]")
        ax[0].set_ylabel("cumulative probability")
        ax[0].legend()
        f.suptitle(f"{suite}: start-to-end localization error (paper Figs. 11, 16)")
        written.append(save(f, fig_dir, f"slam_{suite}_localization_cdf.png"))
        # Fig. 13: angular speed error against true angular speed.
        f, ax = plt.subplots(figsize=(6, 4))
        for c, d in per.items():
            b = d["angular_error_by_speed"]
            if b:
                s = np.array([x["speed"] for x in b])
                m = np.array([x["mean"] for x in b])
                sd = np.array([x["std"] for x in b])
                ax.plot(s, m, marker="o", label=CONFIGS[c][1])
                ax.fill_between(s, m - sd, m + sd, alpha=0.2)
        ax.set_xlabel("true angular speed [rad/s]")
        ax.set_ylabel("angular speed error [rad/s] (mean ± std)")
        ax.legend()
        ax.set_title(f"{suite}: angular speed error at 100 Hz (paper Fig. 13)")
        written.append(save(f, fig_dir, f"slam_{suite}_angular_error_vs_speed.png"))
        # Fig. 14: linear speed error distribution.
        f, ax = plt.subplots(figsize=(6, 4))
        for c, d in per.items():
            h = d["linear_error_histogram"]
            x = (np.arange(len(h["counts"])) + 0.5) * h["bin_width"]
            ax.step(x, h["counts"], where="mid",
                    label=f"{CONFIGS[c][1]} ({d['linear_errors_above_3mps']} > 3 m/s)")
        ax.set_yscale("symlog")
        ax.axvline(LARGE_LINEAR_ERROR_MPS, color="k", lw=0.5)
        ax.set_xlabel("linear speed error [m/s] (last bin: ≥ 6)")
        ax.set_ylabel("samples")
        ax.legend()
        ax.set_title(f"{suite}: linear speed error at 100 Hz (paper Fig. 14)")
        written.append(save(f, fig_dir, f"slam_{suite}_linear_error_hist.png"))
        # Fig. 15: errors at scan boundaries.
        f, ax = plt.subplots(1, 2, figsize=(10, 4))
        names = [c for c in per if per[c]["boundary_linear_mps"]]
        if names:
            ax[0].boxplot([per[c]["boundary_linear_mps"] for c in names], showfliers=False)
            ax[1].boxplot([per[c]["boundary_angular_radps"] for c in names], showfliers=False)
            for a in ax:
                a.set_xticks(range(1, len(names) + 1), [CONFIGS[c][1] for c in names], fontsize=7)
        ax[0].set_ylabel("linear speed error [m/s]")
        ax[1].set_ylabel("angular speed error [rad/s]")
        f.suptitle(f"{suite}: speed error at scan boundaries (paper Fig. 15)")
        written.append(save(f, fig_dir, f"slam_{suite}_boundary_errors.png"))
    return written


def save(f, d, name):
    import matplotlib.pyplot as plt
    path = os.path.join(d, name)
    f.tight_layout()
    f.savefig(path, dpi=110)
    plt.close(f)
    return path


# ---------------------------------------------------------------------------------------------
# Command line

def make_quick_runs(opts):
    """--quick: two short runs (one per suite) made with rigsim into OUT/runs."""
    runs = []
    for suite in ("hrmc", "tigs"):
        d = os.path.join(opts.out, "runs", f"{suite}_quick")
        if not os.path.exists(os.path.join(d, "run.lcm")):
            subprocess.run([opts.rigsim, suite, "--seed", "1", "--duration", str(opts.quick_duration),
                            "--lcm", "--out", d], check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
        runs.append(d)
    return runs


def expand_runs(paths):
    """Run folders, or folders of run folders (rigsim suite output)."""
    runs = []
    for p in paths:
        if os.path.exists(os.path.join(p, "truth.tum")):
            runs.append(p)
        elif os.path.isdir(p):
            runs += sorted(os.path.join(p, d) for d in os.listdir(p)
                           if os.path.exists(os.path.join(p, d, "truth.tum")))
        else:
            raise SystemExit(f"rigeval slam: {p}: not a run folder")
    return runs


EXIT_RULE = "Exit status: 0 ok (a degraded run too), 1 failure, 2 usage or bad input."  # util/exit_codes.hpp


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="rigeval slam", description=__doc__.split("\n")[0],
                                 epilog=EXIT_RULE)
    ap.add_argument("runs", nargs="*", help="run folders or folders of runs (rigsim suite)")
    ap.add_argument("--out", required=True, help="output folder (mapper outputs are reused)")
    ap.add_argument("--configs", default=",".join(DEFAULT_CONFIGS),
                    help="comma list of " + ", ".join(CONFIGS))
    ap.add_argument("--jobs", type=int, default=1, help="mapper processes at once")
    ap.add_argument("--json", action="store_true", help="print the figures' data as JSON")
    ap.add_argument("--quick", action="store_true",
                    help="CI path: two short rigsim runs (hrmc, tigs) when no RUNS are given")
    ap.add_argument("--quick-duration", type=float, default=5.0)
    ap.add_argument("--rigmap", default=os.environ.get("RIGMAP", default_binary("host", "app", "rigmap")))
    ap.add_argument("--rigsim", default=os.environ.get("RIGSIM", default_binary("tools", "rigsim", "rigsim")))
    ap.add_argument("--scan-dumper", default=default_binary("tools", "rigeval", "rigeval_scans"))
    ap.add_argument("--kiss-python", default=os.environ.get(
        "RIGEVAL_KISS_PYTHON", default_binary("rigeval-kiss-venv", "bin", "python")))
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--no-run", action="store_true",
                    help="only evaluate outputs already in OUT (a missing one is skipped)")
    o = ap.parse_args(argv)
    o.configs = [c for c in o.configs.split(",") if c]
    for c in o.configs:
        if c not in CONFIGS:
            ap.error(f"unknown config '{c}' (one of {', '.join(CONFIGS)})")
    if not o.runs and not o.quick:
        ap.error("no RUNS given (or --quick)")
    return o


def main(argv=None):
    o = parse_args(sys.argv[1:] if argv is None else argv)
    os.makedirs(o.out, exist_ok=True)
    runs = expand_runs(o.runs) if o.runs else make_quick_runs(o)
    jobs = [(r, c) for r in runs for c in o.configs]
    outputs = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, o.jobs)) as ex:
        for run_dir, c, out_dir, how, err in ex.map(lambda rc: map_one(o, *rc), jobs):
            outputs[(run_dir, c)] = (out_dir, how, err)
            print(f"rigeval slam: {run_key(run_dir)} {c}: {how}"
                  + (f" ({err})" if err else ""), file=sys.stderr)
    per_run = []
    for r in runs:
        scene = read_pcd(os.path.join(r, "scene.pcd"))
        entry = {"run": run_key(r), "path": os.path.abspath(r),
                 "suite": run_suite_name(r), "configs": {}}
        for c in o.configs:
            out_dir, how, err = outputs[(r, c)]
            if err:
                entry["configs"][c] = {"skipped": err, "ok": False}
                continue
            entry["configs"][c] = evaluate_output(r, out_dir, scene)
            entry["configs"][c]["mapper_run"] = how
        per_run.append(entry)
    agg = aggregate(per_run, o.configs)
    fig = figures_data(per_run, o.configs)
    table = table_markdown(agg, o.configs)
    with open(os.path.join(o.out, "table.md"), "w") as f:
        f.write(table)
    written = [] if o.no_figures else plot_figures(fig, os.path.join(o.out, "figures"))
    slim = []
    for e in per_run:
        s = dict(e, configs={})
        for c, res in e["configs"].items():
            res = dict(res)
            if "along_run" in res:
                res["along_run"] = {k: v for k, v in res["along_run"].items() if not isinstance(v, list)}
            s["configs"][c] = res
        slim.append(s)
    doc = {"definitions": {"overlap_threshold_m": OVERLAP_THRESHOLD_M,
                           "overlap_rule": OVERLAP_RULE,
                           "scene_margin_m": SCENE_MARGIN_M,
                           "failure_outlier_fraction": FAILURE_OUTLIER_FRACTION,
                           "density_voxel_m": DENSITY_VOXEL_M,
                           "along_run_rate_hz": ALONG_RUN_RATE_HZ,
                           "large_linear_error_mps": LARGE_LINEAR_ERROR_MPS},
           "configs": {c: CONFIGS[c][1] for c in o.configs},
           "paper": PAPER, "summary": agg, "figures": fig, "runs": slim, "pngs": written}
    with open(os.path.join(o.out, "slam.json"), "w") as f:
        json.dump(doc, f, indent=1)
    sys.stderr.write(table)
    if o.json:
        json.dump(doc, sys.stdout)
        sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
