#!/usr/bin/python3
"""Tests of rigeval slam (tools/rigeval/slam.py): every metric on a hand-made case with a known
answer, and the --quick path end to end. Run by rigeval_slam_test.cpp (CTest label tools), or
directly: /usr/bin/python3 test/tools/rigeval_slam_test.py [-v] [Class]."""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "tools", "rigeval"))
import kiss  # noqa: E402
import motion  # noqa: E402
import slam  # noqa: E402

BUILD = os.environ.get("TUMBLE_BINARY_DIR", os.path.join(REPO, "build"))


def circle_truth(t0=1000.0, duration=3.0, rate=1000.0):
    """T_world_lidar moving on a circle (r 2 m, 0.5 rad/s) and spinning about a tilted axis
    (1.5 rad/s), sampled at `rate`."""
    t = t0 + np.arange(int(duration * rate) + 1) / rate
    s = t - t0
    p = np.stack([2 * np.cos(0.5 * s), 2 * np.sin(0.5 * s), 1.0 + 0.1 * s], axis=1)
    axis = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    q = np.array([slam.quat_from_axis_angle(axis, 1.5 * x) for x in s])
    return slam.Trajectory(t, p, q)


def in_map_frame(traj, q_mw, p_mw):
    """The same poses expressed in another frame: T_map_lidar = T_map_world T_world_lidar."""
    qs = np.broadcast_to(q_mw, traj.q.shape)
    return slam.Trajectory(traj.t, slam.quat_rotate(qs, traj.p) + p_mw, slam.quat_mul(qs, traj.q))


Q_MW = slam.quat_from_axis_angle([1.0, 2.0, -0.5], 0.7)
P_MW = np.array([3.0, -1.0, 0.4])


class StartEnd(unittest.TestCase):
    def test_perfect_estimate_in_another_frame_has_no_error(self):
        truth = circle_truth()
        est = in_map_frame(slam.Trajectory(truth.t[::10], truth.p[::10], truth.q[::10]), Q_MW, P_MW)
        trans, rot = slam.start_end_error(est, truth)
        # Only float rounding: 1e-9 m / rad is far below any real error.
        self.assertLess(trans, 1e-9)
        self.assertLess(rot, 1e-9)

    def test_known_end_perturbation_is_measured_exactly(self):
        truth = circle_truth()
        est = in_map_frame(slam.Trajectory(truth.t[::10], truth.p[::10], truth.q[::10]), Q_MW, P_MW)
        # T_end_est = T_end_true * D, D = (translation (0.3, -0.4, 0), 0.2 rad about (1, 1, 0)):
        # E = T_rel_true^-1 T_rel_est = D, so the errors are |t_D| = 0.5 m and 0.2 rad.
        dq = slam.quat_from_axis_angle([1.0, 1.0, 0.0], 0.2)
        est.p[-1] = est.p[-1] + slam.quat_rotate(est.q[-1], np.array([0.3, -0.4, 0.0]))
        est.q[-1] = slam.quat_mul(est.q[-1], dq)
        trans, rot = slam.start_end_error(est, truth)
        self.assertAlmostEqual(trans, 0.5, places=9)
        self.assertAlmostEqual(rot, 0.2, places=9)

    def test_truth_is_interpolated_at_the_estimate_times(self):
        truth = circle_truth()
        # Estimate times fall between truth samples: the truth is interpolated, so the error
        # stays at the interpolation level (chord of 1 ms of a 1 m/s arc: < 1e-6 m).
        times = truth.t[0] + 0.0004 + np.arange(0, 2.9, 0.01)
        p, q = truth.at(times)
        trans, rot = slam.start_end_error(in_map_frame(slam.Trajectory(times, p, q), Q_MW, P_MW),
                                          truth)
        self.assertLess(trans, 1e-6)
        self.assertLess(rot, 1e-6)


class MapOverlap(unittest.TestCase):
    @staticmethod
    def plane_scene():
        g = np.arange(-10.0, 10.0, 0.1)
        x, y = np.meshgrid(g, g)
        return np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)

    @staticmethod
    def map_points(n_in, n_out):
        """n_in points 0.1 m above the plane, n_out 1 m above it, each in its own 0.15 m voxel
        (0.3 m apart), so the density filter keeps them all."""
        rng = np.random.default_rng(7)
        cells = rng.permutation(60 * 60)[: n_in + n_out]
        xy = np.stack([cells % 60, cells // 60], axis=1) * 0.3 - 8.8
        z = np.where(np.arange(len(cells)) < n_in, 0.1, 1.0)
        return np.concatenate([xy, z[:, None]], axis=1)

    def test_known_outlier_fraction(self):
        scene = self.plane_scene()
        r = slam.map_overlap(self.map_points(800, 200), scene)
        self.assertEqual(r["points"], 1000)
        self.assertAlmostEqual(r["overlap"], 0.8, places=12)
        self.assertTrue(r["failure"])  # 20 % outliers > 15 %
        r = slam.map_overlap(self.map_points(900, 100), scene)
        self.assertAlmostEqual(r["overlap"], 0.9, places=12)
        self.assertFalse(r["failure"])  # 10 % outliers

    def test_density_filter_counts_a_voxel_once(self):
        scene = self.plane_scene()
        pts = self.map_points(800, 200)
        # 50 more points 1-5 cm from the first inlier, in its 0.15 m voxel (it sits 5 cm from
        # the voxel's lower corner in x and y): still 1000 points, 80 % overlap.
        extra = pts[:1] + np.linspace(0.01, 0.05, 50)[:, None] * np.array([1.0, 1.0, 0.0])
        r = slam.map_overlap(np.concatenate([pts, extra]), scene)
        self.assertEqual(r["points"], 1000)
        self.assertAlmostEqual(r["overlap"], 0.8, places=12)

    def test_threshold_is_0_25_m(self):
        scene = self.plane_scene()
        pts = np.array([[0.0, 0.0, 0.24], [1.0, 0.0, 0.26]])  # above grid points
        self.assertAlmostEqual(slam.map_overlap(pts, scene)["overlap"], 0.5)

    def test_points_beyond_the_scene_coverage_lower_the_overlap(self):
        """Every map point is judged: 250 points on the plane's continuation 12-14 m from a
        path at the origin, where the scene (a 10 m disc) has no surface, are outliers now;
        the old rule left them out (overlap_covered_only)."""
        g = np.arange(-10.0, 10.0, 0.1)
        x, y = np.meshgrid(g, g)
        disc = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
        disc = disc[np.hypot(disc[:, 0], disc[:, 1]) <= 10.0]
        t = 1000.0 + np.arange(11) / 10.0  # still at the origin, 1 s
        truth = slam.Trajectory(t, np.zeros((11, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (11, 1)))
        inner = self.map_points(900, 100)
        inner = inner * np.array([0.7, 0.7, 1.0])  # within 8.8 * 0.7 * sqrt(2) < 9 m
        az = np.arange(250) * (2 * math.pi / 250)
        rad = 12.0 + 2.0 * (np.arange(250) % 5) / 4.0  # 12-14 m, one point a 0.15 m voxel
        far = np.stack([rad * np.cos(az), rad * np.sin(az), np.zeros(250)], axis=1)
        r = slam.map_overlap(np.concatenate([inner, far]), disc, truth)
        self.assertEqual(r["points"], 1250)
        self.assertEqual(r["points_beyond_coverage"], 250)
        self.assertAlmostEqual(r["overlap"], 900 / 1250, places=12)
        self.assertTrue(r["failure"])  # 28 % outliers
        self.assertAlmostEqual(r["overlap_covered_only"], 0.9, places=12)
        self.assertFalse(r["failure_covered_only"])  # the old rule: 10 % of the judged points
        self.assertEqual(r["overlap_rule"], slam.OVERLAP_RULE)
        # Without the far points both rules agree.
        r = slam.map_overlap(inner, disc, truth)
        self.assertEqual(r["points_beyond_coverage"], 0)
        self.assertAlmostEqual(r["overlap"], r["overlap_covered_only"], places=12)

    def test_map_is_put_in_the_world_by_the_truth(self):
        """evaluate_output on files: a map in the map frame (first pose ≠ identity) with 10 %
        outliers, the truth in the world; a wrong alignment would make the plane an outlier."""
        d = tempfile.mkdtemp(prefix="rigeval_slam_test_")
        try:
            truth = circle_truth(duration=1.0)
            slam.write_tum(os.path.join(d, "truth.tum"), truth)
            slam.write_pcd(os.path.join(d, "scene.pcd"), self.plane_scene())
            out = os.path.join(d, "out")
            os.makedirs(out)
            est = in_map_frame(slam.Trajectory(truth.t[::10], truth.p[::10], truth.q[::10]),
                               Q_MW, P_MW)
            slam.write_tum(os.path.join(out, "trajectory.tum"), est)
            world = self.map_points(900, 100)
            qs = np.broadcast_to(Q_MW, (len(world), 4))
            slam.write_pcd(os.path.join(out, "map.pcd"), slam.quat_rotate(qs, world) + P_MW)
            r = slam.evaluate_output(d, out)
            # float32 PCD storage moves points by ~1e-6 m: counts are unaffected.
            self.assertAlmostEqual(r["map"]["overlap"], 0.9, places=12)
            self.assertFalse(r["map"]["failure"])
            self.assertLess(r["start_end_translation_m"], 1e-6)
        finally:
            shutil.rmtree(d)


def jumpy_estimate(truth, jump_scan, jump_m, rot_scan, rot_rad):
    """A mapper-like trajectory: scans of 0.1 s with states every 10 ms, each scan's first state
    repeating the previous scan's last time; from scan `jump_scan` on, every state is shifted by
    jump_m (an ICP correction at the boundary), from scan `rot_scan` on, rotated by rot_rad
    about the lidar z (right-multiplied, so the spin axis is unchanged)."""
    lines_t, lines_p, lines_q, starts = [], [], [], []
    dq = slam.quat_from_axis_angle([0.0, 0.0, 1.0], rot_rad)
    for k in range(10):
        ts = truth.t[0] + (10 * k + np.arange(11)) / 100.0  # repeated times are equal
        p, q = truth.at(ts)
        if k >= jump_scan:
            p = p + jump_m
        if k >= rot_scan:
            q = slam.quat_mul(q, np.broadcast_to(dq, q.shape))
        starts.append(ts[0])
        lines_t += list(ts)
        lines_p += list(p)
        lines_q += list(q)
    return slam.Trajectory(lines_t, lines_p, lines_q), np.array(starts)


def spin_truth():
    """1 m/s along x, 2 rad/s about z, at 1 kHz for 1.2 s."""
    t = 1000.0 + np.arange(1201) / 1000.0
    s = t - 1000.0
    p = np.stack([s, np.zeros_like(s), np.zeros_like(s)], axis=1)
    q = np.array([slam.quat_from_axis_angle([0, 0, 1], 2.0 * x) for x in s])
    return slam.Trajectory(t, p, q)


class BoundarySpeed(unittest.TestCase):
    def test_known_jump_at_one_boundary(self):
        truth = spin_truth()
        est, starts = jumpy_estimate(truth, jump_scan=3, jump_m=np.array([0.0, 0.05, 0.0]),
                                     rot_scan=6, rot_rad=0.02)
        lin, ang, times = slam.boundary_speed_errors(est, starts, truth)
        self.assertEqual(len(lin), 9)  # every scan start but the first
        # Boundary of scan 3: the 10 ms interval ending there moves (0.01, 0.05, 0) m against
        # the truth's (0.01, 0, 0): |speed| sqrt(26) - 1 m/s; the interval after it is clean.
        self.assertAlmostEqual(lin[2], math.sqrt(26.0) - 1.0, places=6)
        # Boundary of scan 6: 0.02 + 0.02 rad in 10 ms against 2 rad/s: 2 rad/s error.
        self.assertAlmostEqual(ang[5], 2.0, places=6)
        others = [i for i in range(9) if i not in (2, 5)]
        # Elsewhere the estimate is the truth resampled: rounding of the printed-free arrays.
        self.assertLess(np.max(lin[others]), 1e-6)
        self.assertLess(np.max(ang[[i for i in range(9) if i != 5]]), 1e-6)
        self.assertLess(np.max(lin[5]), 1e-6)

    def test_jump_at_the_repeated_time(self):
        truth = spin_truth()
        est, _ = jumpy_estimate(truth, 3, np.array([0.0, 0.05, 0.0]), 6, 0.02)
        lin, ang = slam.boundary_jumps(est)
        self.assertEqual(len(lin), 9)
        self.assertAlmostEqual(lin[2], 0.05, places=9)
        self.assertAlmostEqual(ang[5], 0.02, places=9)
        self.assertLess(np.max(np.delete(lin, 2)), 1e-9)
        self.assertLess(np.max(np.delete(ang, 5)), 1e-9)

    def test_repeated_time_keeps_the_scan_start_pose(self):
        truth = spin_truth()
        est, _ = jumpy_estimate(truth, 3, np.array([0.0, 0.05, 0.0]), 99, 0.0)
        d = est.dedupe()
        self.assertEqual(len(d), 10 * 10 + 1)
        k = int(np.argmin(np.abs(d.t - (1000.0 + 0.3))))
        self.assertAlmostEqual(d.p[k][1], 0.05, places=12)  # the shifted (new scan's) pose

    def test_along_run_counts_the_jump_above_3_mps(self):
        truth = spin_truth()
        est, _ = jumpy_estimate(truth, 3, np.array([0.0, 0.05, 0.0]), 99, 0.0)
        lin, ang, lin_t, ang_t = slam.along_run_speed_errors(est, truth)
        self.assertEqual(len(lin), 100)  # 1.0 s at 100 Hz: 101 grid points
        self.assertEqual(int(np.count_nonzero(lin > 3.0)), 1)
        self.assertAlmostEqual(float(np.max(lin)), math.sqrt(26.0) - 1.0, places=6)
        np.testing.assert_allclose(lin_t, 1.0, atol=1e-9)
        np.testing.assert_allclose(ang_t, 2.0, atol=1e-6)


class Helpers(unittest.TestCase):
    def test_matrix_to_quat_round_trip(self):
        rng = np.random.default_rng(3)
        for angle in (0.0, 0.5, 3.0, math.pi - 1e-3, math.pi):
            for _ in range(5):
                q = slam.quat_from_axis_angle(rng.normal(size=3), angle)
                back = kiss.matrix_to_quat(slam.quat_to_matrix(q))
                self.assertLess(float(slam.quat_angle(slam.quat_mul(slam.quat_conj(q), back))), 1e-7)

    def test_pcd_round_trip(self):
        d = tempfile.mkdtemp(prefix="rigeval_slam_test_")
        try:
            xyz = np.array([[1.0, 2.0, 3.0], [-4.5, 0.25, 1e3]])
            slam.write_pcd(os.path.join(d, "a.pcd"), xyz)
            np.testing.assert_array_equal(slam.read_pcd(os.path.join(d, "a.pcd")), xyz)
        finally:
            shutil.rmtree(d)


class ScanMotion(unittest.TestCase):
    """rigeval motion (tools/rigeval/motion.py) on trajectories with a known answer."""

    def test_constant_spin_is_predicted_exactly(self):
        # A screw: 2 rad/s about z and 1 m/s along z, 1.2 s: 0.2 rad and 0.1 m a 10 Hz scan, the
        # same motion in the body frame every scan, so the prediction error is 0 (to rounding).
        # (spin_truth's travel along world x turns in the body frame: not constant velocity.)
        truth = spin_truth()
        truth = slam.Trajectory(truth.t, truth.p[:, [1, 2, 0]], truth.q)
        m = motion.scan_motion(truth, 10.0, max_range_m=20.0)
        self.assertEqual(len(m["rotation_rad"]), 11)  # 13 scan poses: 12 scans, 11 predicted
        np.testing.assert_allclose(m["rotation_rad"], 0.2, atol=1e-9)
        np.testing.assert_allclose(m["travel_m"], 0.1, atol=1e-9)
        self.assertLess(float(np.max(m["cv_error_rad"])), 1e-9)
        self.assertLess(float(np.max(m["cv_error_m"])), 1e-9)

    def test_a_change_of_spin_rate_is_the_prediction_error(self):
        # 1 rad/s about z for 0.5 s, then 3 rad/s: scans turn 0.1 rad, then 0.3 rad; the scan
        # after the change is predicted at 0.1 rad and is off by 0.2 rad; a point at 20 m moves
        # 2 * 20 * sin(0.1) = 3.99 m (KISS-ICP's model deviation); the rest are exact.
        t = 1000.0 + np.arange(1001) / 1000.0
        s = t - 1000.0
        angle = np.where(s <= 0.5, s, 0.5 + 3.0 * (s - 0.5))
        q = np.array([slam.quat_from_axis_angle([0, 0, 1], a) for a in angle])
        m = motion.scan_motion(slam.Trajectory(t, np.zeros((len(t), 3)), q), 10.0, 20.0)
        np.testing.assert_allclose(np.sort(m["rotation_rad"]), [0.1] * 4 + [0.3] * 5, atol=1e-9)
        err = m["cv_error_rad"]
        self.assertAlmostEqual(float(np.max(err)), 0.2, places=9)
        self.assertEqual(int(np.count_nonzero(err > 1e-9)), 1)
        self.assertAlmostEqual(float(np.max(m["cv_displacement_at_max_range_m"])),
                               40.0 * math.sin(0.1), places=9)

    def test_rest_is_left_out(self):
        # At rest for 1 s, then the spin: only scans while it moves (and the one predicted from
        # the last still scan) count.
        t = 1000.0 + np.arange(2201) / 1000.0
        s = np.maximum(t - 1001.0, 0.0)
        q = np.array([slam.quat_from_axis_angle([0, 0, 1], 2.0 * a) for a in s])
        m = motion.scan_motion(slam.Trajectory(t, np.zeros((len(t), 3)), q), 10.0)
        self.assertEqual(len(m["rotation_rad"]), 12)  # scans 10-21 of 0-21
        self.assertNotIn("cv_displacement_at_max_range_m", m)


class QuickPath(unittest.TestCase):
    """`rigeval slam --quick` end to end: rigsim makes 2 short runs, rigmap maps them."""

    def test_quick_json_keys(self):
        rigmap = os.path.join(BUILD, "host", "app", "rigmap")
        rigsim = os.path.join(BUILD, "tools", "rigsim", "rigsim")
        for exe in (rigmap, rigsim):
            if not os.access(exe, os.X_OK):
                self.skipTest(f"{exe} is not built")
        d = tempfile.mkdtemp(prefix="rigeval_slam_quick_")
        try:
            r = subprocess.run([sys.executable, os.path.join(REPO, "tools", "rigeval", "rigeval"),
                                "slam", "--quick", "--quick-duration", "4", "--out", d, "--json",
                                "--configs", "icp,saave-stretch,kiss", "--rigmap", rigmap,
                                "--rigsim", rigsim,
                                "--scan-dumper", os.path.join(BUILD, "tools", "rigeval", "rigeval_scans")],
                               capture_output=True, text=True, timeout=600)
            self.assertEqual(r.returncode, 0, r.stderr)
            doc = json.loads(r.stdout)
            for key in ("definitions", "configs", "paper", "summary", "figures", "runs", "pngs"):
                self.assertIn(key, doc)
            self.assertEqual(sorted(doc["summary"]), ["hrmc", "tigs"])
            for suite in ("hrmc", "tigs"):
                s = doc["summary"][suite]["saave-stretch"]
                for key in ("start_end_translation_median_m", "start_end_rotation_median_rad",
                            "overlap_mean", "failures", "boundary_linear_median_mps",
                            "boundary_angular_median_radps", "along_linear_above_3mps"):
                    self.assertIn(key, s)
                self.assertEqual(s["runs"], 1)
                self.assertGreater(s["boundaries"], 10)  # 4 s of 10 Hz scans
                self.assertIn("icp", doc["figures"][suite])
            self.assertTrue(os.path.exists(os.path.join(d, "table.md")))
            for png in doc["pngs"]:
                self.assertGreater(os.path.getsize(png), 1000)
            # KISS-ICP either ran or says why not (no venv / dumper in CI).
            k = doc["runs"][0]["configs"]["kiss"]
            self.assertTrue(k.get("ok") or "skipped" in k, k)
        finally:
            shutil.rmtree(d)


class PositiveControl(unittest.TestCase):
    """The harness can pass a peer: KISS-ICP maps hrmc seed 0's static start (--duration 2.0:
    the rig still until 2.0 s), with no failure and a start-to-end error near zero. No moving
    rigsim segment was found that KISS-ICP maps (docs/slam-evaluation.md "KISS-ICP, measured");
    this control shows that a KISS-ICP failure elsewhere is its own, not the alignment's, the
    timestamps' or the overlap's. About 10 s."""

    def test_kiss_maps_the_static_start(self):
        rigsim = os.path.join(BUILD, "tools", "rigsim", "rigsim")
        dumper = os.path.join(BUILD, "tools", "rigeval", "rigeval_scans")
        venv_py = os.environ.get("RIGEVAL_KISS_PYTHON",
                                 os.path.join(BUILD, "rigeval-kiss-venv", "bin", "python"))
        for exe in (rigsim, dumper, venv_py):
            if not os.access(exe, os.X_OK):
                self.skipTest(f"{exe} is not there (tools/rigeval/setup-kiss makes the venv)")
        d = tempfile.mkdtemp(prefix="rigeval_slam_control_")
        try:
            run = os.path.join(d, "hrmc", "run_000")
            subprocess.run([rigsim, "hrmc", "--seed", "0", "--duration", "2.0", "--lcm",
                            "--out", run], check=True, capture_output=True, timeout=120)
            r = subprocess.run([sys.executable, os.path.join(REPO, "tools", "rigeval", "rigeval"),
                                "slam", run, "--out", os.path.join(d, "eval"), "--json",
                                "--no-figures", "--configs", "kiss", "--scan-dumper", dumper,
                                "--kiss-python", venv_py],
                               capture_output=True, text=True, timeout=300)
            self.assertEqual(r.returncode, 0, r.stderr)
            k = json.loads(r.stdout)["runs"][0]["configs"]["kiss"]
            self.assertTrue(k["ok"], k)
            self.assertEqual(k["kiss_settings"]["max_range_m"], 20.0)  # the hrmc room's
            self.assertFalse(k["map"]["failure"], k["map"])
            self.assertGreater(k["map"]["overlap"], 0.95)
            # Measured 0.001 m, 0.000 rad; 2 cm / 0.01 rad leave room for KISS-ICP's rounding.
            self.assertLess(k["start_end_translation_m"], 0.02)
            self.assertLess(k["start_end_rotation_rad"], 0.01)
        finally:
            shutil.rmtree(d)


if __name__ == "__main__":
    unittest.main()
