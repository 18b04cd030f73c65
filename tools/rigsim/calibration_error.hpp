// Calibration as a rig's owner measures it, not as it is (docs/rigsim.md "Calibration as
// measured"): the errors of the centre of mass found by hand balancing (paper §5: "balancing
// the system on a single point on each face") and of the sensor poses taken from the CAD model
// of the mounts, drawn once per run. The log's calibration message and rigd.toml carry the
// measured rig; run.yaml keeps the truth and the drawn errors. No I/O.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/so3.hpp"
#include "rig/rig.hpp"

namespace tumble::rigsim {

struct CalibrationErrorParams {
    // Balancing: the rig stays balanced while its COM is anywhere above the contact patch, so
    // each balance places the COM's two horizontal coordinates uniformly within +-w/2 of the
    // marked point. w: the breadth of an adult fingertip, the "index finger breadth, distal"
    // of ISO 7250-1, about 16-20 mm in adults; 18 mm taken.
    double balance_contact_width_m = 0.018;
    // Each rig axis is horizontal when the rig stands on four of its six faces: four balances
    // a coordinate, averaged.
    int balances_per_axis = 4;
    // Marking the balance point on the tube cage and measuring it to the rig origin with a
    // steel rule (1 mm graduations): sigma per axis [m].
    double com_measure_sigma_m = 0.001;
    // Sensor poses from the CAD model: a sensor bolted through clearance holes moves within
    // the holes' play. ISO 273 "medium" clearance for M3 is 3.4 mm (0.2 mm radial play); the
    // sensor's measurement origin inside its housing and the mount's own tolerance add to it:
    // +-1 mm per axis taken (uniform).
    double mount_translation_halfwidth_m = 0.001;
    // 0.2 mm of play at each end of a 25-30 mm bolt pattern turns the sensor by up to
    // atan(0.4 / 27) = 0.85 deg about the mount normal, less about the others: +-0.5 deg per
    // axis taken (uniform).
    double mount_rotation_halfwidth_deg = 0.5;
};

struct SensorCalibrationError {
    std::string name;
    geometry::Vec3 p_m = geometry::Vec3::Zero();      // measured - true position, rig frame
    geometry::Vec3 rot_deg = geometry::Vec3::Zero();  // rotation vector: q_meas = q_true*exp(r)
};

struct CalibrationError {
    geometry::Vec3 com_m = geometry::Vec3::Zero();  // measured - true COM, rig frame
    std::vector<SensorCalibrationError> sensors;
};

// The errors of one run, a stream of the run's seed of their own (the same seed, the same
// errors; the physics and sensors draw from other streams, so they are unchanged by this).
CalibrationError draw_calibration_error(const CalibrationErrorParams& p,
                                        uint64_t seed,
                                        const std::vector<std::string>& sensor_names);

// The rig as measured: the truth with the errors applied (COM, every named sensor's pose).
rigspec::Rig as_measured(const rigspec::Rig& truth, const CalibrationError& e);

}  // namespace tumble::rigsim
