#include "daemon/config.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "config/toml_lite.hpp"

namespace tumble::rigd {

namespace {

using config::Reader;

constexpr int kXsensBauds[] = {4000000,
                               3686400,
                               2000000,
                               921600,
                               460800,
                               230400,
                               115200,
                               76800,
                               57600,
                               38400,
                               28800,
                               19200,
                               14400,
                               9600,
                               4800};
constexpr int kVnBauds[] = {9600, 19200, 38400, 57600, 115200, 128000, 230400, 460800, 921600};

void read_vec3(Reader& r, const std::string& key, Eigen::Vector3d& v) {
    double a[3] = {v.x(), v.y(), v.z()};
    if (r.get_vec(key, a, 3)) v = Eigen::Vector3d(a[0], a[1], a[2]);
}

void read_pose(Reader& r, const std::string& table, rigspec::Rig& rig, const std::string& name) {
    for (auto& s : rig.sensors) {
        if (s.name != name) continue;
        read_vec3(r, table + ".p_rig_m", s.p_rig_sensor_m);
        double q[4] = {
            s.q_rig_sensor.w(), s.q_rig_sensor.x(), s.q_rig_sensor.y(), s.q_rig_sensor.z()};
        if (r.get_vec(table + ".q_rig_wxyz", q, 4)) {
            const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
            if (std::abs(n - 1.0) > 1e-6)
                r.error(table + ".q_rig_wxyz", "quaternion is not unit");
            else
                s.q_rig_sensor = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
        }
    }
}

void read_rig(Reader& r, RigdConfig& c) {
    r.get("rig.name", c.rig.name);
    read_vec3(r, "rig.com_rig_m", c.rig.com_rig_m);
    r.get("rig.mass_kg", c.rig.mass_kg, 0.01, 1000.0);
    read_vec3(r, "rig.cage_min_lidar_m", c.rig.cage_min_lidar_m);
    read_vec3(r, "rig.cage_max_lidar_m", c.rig.cage_max_lidar_m);
}

void read_rs16(Reader& r, RigdConfig& c) {
    auto& d = c.rs16;
    r.get("rs16.enabled", d.enabled);
    r.get("rs16.lidar_address", d.lidar_address);
    r.get("rs16.bind_address", d.bind_address);
    r.get("rs16.msop_port", d.msop_port, 1, 65535);
    r.get("rs16.difop_port", d.difop_port, 1, 65535);
    r.get("rs16.ucwp_port", d.ucwp_port, 1, 65535);
    if (r.get("rs16.rpm", d.rpm, 0, 1200) && d.rpm != 0 && d.rpm != 300 && d.rpm != 600 &&
        d.rpm != 1200)
        r.error("rs16.rpm", "must be 300, 600 or 1200 (rs16.md §2.3), or 0 to keep the lidar's");
    if (r.get("rs16.range_resolution_m", d.range_resolution_m, 0.0, 0.01) &&
        d.range_resolution_m != 0.0 && d.range_resolution_m != 0.005 &&
        d.range_resolution_m != 0.01)
        r.error("rs16.range_resolution_m", "must be 0.005, 0.01, or 0 for the DIFOP rule");
    r.get("rs16.rcvbuf_bytes", d.rcvbuf_bytes, 65536, 1 << 30);
    r.get("rs16.stale_after_s", d.stale_after_s, 0.01, 60.0);
    // Bounded well under the staleness and a 100 ms scan (10 Hz at 600 rpm).
    r.get("rs16.batch_period_s", d.batch_period_s, 0.0, 0.05);
    read_pose(r, "rs16", c.rig, "rs16");
    c.rig.lidar_rpm = d.rpm == 0 ? 600.0 : d.rpm;
    c.rig.lidar_range_resolution_m = d.range_resolution_m;
}

void read_imu(Reader& r,
              const std::string& name,
              ImuDeviceConfig& d,
              RigdConfig& c,
              bool (*baud_ok)(int),
              double max_rate_hz) {
    r.get(name + ".enabled", d.enabled);
    r.get(name + ".device", d.device);
    int baud = d.baud;
    if (r.get(name + ".baud", baud, 1, 4000000)) {
        if (baud_ok(baud))
            d.baud = baud;
        else
            r.error(name + ".baud",
                    "baud rate " + std::to_string(baud) + " is not one the device accepts");
    }
    if (r.get(name + ".initial_baud", d.initial_baud, 1, 4000000) && !baud_ok(d.initial_baud))
        r.error(name + ".initial_baud",
                "baud rate " + std::to_string(d.initial_baud) + " is not one the device accepts");
    r.get(name + ".rate_hz", d.rate_hz, 1.0, max_rate_hz);
    r.get(name + ".stale_after_s", d.stale_after_s, 0.005, 60.0);
    r.get(name + ".config_retries", d.config_retries, 1, 1000);
    r.get(name + ".retry_period_s", d.retry_period_s, 0.01, 10.0);
    r.get(name + ".backoff_max_s", d.backoff_max_s, 0.1, 600.0);
    r.get(name + ".reopen_max_s", d.reopen_max_s, 0.01, 60.0);
    if (name == "mti30") r.get(name + ".require_mti10_id", d.require_mti10_id);
    read_pose(r, name, c.rig, name);
    for (auto& i : c.rig.imus) {
        if (i.name != name) continue;
        i.rate_hz = d.rate_hz;
        r.get(name + ".gyro_saturation_radps", i.gyro_saturation_radps, 0.1, 100.0);
        r.get(name + ".accel_saturation_mps2", i.accel_saturation_mps2, 1.0, 2000.0);
        r.get(name + ".gyro_noise_density", i.gyro_noise_density, 0.0, 1.0);
        r.get(name + ".accel_noise_density", i.accel_noise_density, 0.0, 1.0);
        r.get(name + ".gyro_bias_walk", i.gyro_bias_walk, 0.0, 1.0);
        r.get(name + ".accel_bias_walk", i.accel_bias_walk, 0.0, 10.0);
    }
    // Data a 115200-baud line cannot carry (DESIGN.md "Rates": a 54-byte MTi-30 frame at
    // 400 Hz is 216 kbit/s): 10 bits per byte on the wire, 60 bytes a frame with margin.
    if (d.enabled && d.rate_hz * 60.0 * 10.0 > d.baud * 0.9)
        r.error(name + ".baud",
                "baud " + std::to_string(d.baud) + " cannot carry " +
                    std::to_string(static_cast<int>(d.rate_hz)) +
                    " Hz of output: raise the baud rate");
}

void read_saave(Reader& r, RigdConfig& c) {
    auto& s = c.saave;
    r.get("saave.gyro_margin_radps", s.detector.gyro_margin_radps, 0.0, 5.0);
    r.get("saave.jerk_psd_rad2ps5", s.smoother.jerk_psd_rad2ps5, 1e-6, 1e12);
    r.get("saave.estimate_var_rad2ps2", s.smoother.estimate_var_rad2ps2, 1e-9, 1e6);
    r.get("saave.min_lever_arm_m", s.estimator.min_lever_arm_m, 0.0, 1.0);
    r.get("saave.multi_axis_from_prior", s.estimator.options.multi_axis_from_prior);
    r.get("saave.flight_gate", s.estimator.options.flight_gate);
    r.get("saave.tangential_check", s.estimator.options.tangential_check);
    r.get("saave.lower_bound_when_rejected", s.lower_bound_when_rejected);
}

// The SAAVE parameters that follow from the rig and the MTi-30's rate.
void derive_saave(RigdConfig& c) {
    const auto* imu = c.rig.imu("mti30");
    if (!imu) return;
    c.saave.imu.gyro_saturation_radps = {
        imu->gyro_saturation_radps, imu->gyro_saturation_radps, imu->gyro_saturation_radps};
    c.saave.imu.accel_range_mps2 = imu->accel_saturation_mps2;
    if (auto t = c.rig.lever_arm_imu_m("mti30"))
        c.saave.imu.lever_arm_imu_m = {t->x(), t->y(), t->z()};
    c.saave.smoother.gyro_var_rad2ps2 =
        saave::discrete_variance_from_density(imu->gyro_noise_density, imu->rate_hz);
}

void read_rest(Reader& r, RigdConfig& c) {
    r.get("lcm.url", c.lcm.url);
    r.get("log.enabled", c.log.enabled);
    r.get("log.dir", c.log.dir);
    r.get("log.rotate_bytes", c.log.rotate_bytes, 1 << 20, int64_t{1} << 40);
    r.get("log.sync_period_s", c.log.sync_period_s, 0.01, 3600.0);
    r.get("can.enabled", c.can.enabled);
    r.get("can.interface", c.can.interface);
    r.get("watchdog.enabled", c.watchdog.enabled);
    r.get("health_period_s", c.health_period_s, 0.1, 60.0);
}

}  // namespace

bool xsens_baud_ok(int baud) {
    return std::find(std::begin(kXsensBauds), std::end(kXsensBauds), baud) != std::end(kXsensBauds);
}
bool vn100_baud_ok(int baud) {
    return std::find(std::begin(kVnBauds), std::end(kVnBauds), baud) != std::end(kVnBauds);
}

void parse_config(const std::string& text,
                  const std::string& file,
                  RigdConfig& out,
                  std::vector<std::string>& errors) {
    config::Document doc;
    if (auto e = config::parse(text, doc)) {
        errors.push_back(file + ":" + std::to_string(e->line) + ": " + e->message);
        return;
    }
    Reader r(doc, file);
    RigdConfig c;
    read_rig(r, c);
    read_rs16(r, c);
    read_imu(r, "mti30", c.mti30, c, xsens_baud_ok, 400.0);
    read_imu(r, "vn100", c.vn100, c, vn100_baud_ok, 400.0);
    read_saave(r, c);
    read_rest(r, c);
    r.check_unknown();
    errors.insert(errors.end(), r.errors().begin(), r.errors().end());
    if (!c.rs16.enabled && !c.mti30.enabled && !c.vn100.enabled)
        errors.push_back(file + ": no device enabled (rs16, mti30, vn100)");
    for (const auto* d : {&c.mti30, &c.vn100})
        if (d->enabled && d->device.empty())
            errors.push_back(file + ": an enabled IMU needs a 'device' path");
    for (const auto& p : c.rig.validate()) errors.push_back(file + ": rig: " + p);
    derive_saave(c);
    out = std::move(c);
}

void load_config(const std::string& file, RigdConfig& out, std::vector<std::string>& errors) {
    std::ifstream f(file, std::ios::binary);
    if (!f) {
        errors.push_back(file + ": cannot read: " + std::strerror(errno));
        return;
    }
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    parse_config(text, file, out, errors);
}

}  // namespace tumble::rigd
