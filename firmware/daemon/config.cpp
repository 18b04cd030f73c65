#include "daemon/config.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "config/reader.hpp"
#include "rig/rig_file.hpp"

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

void read_rs16(Reader& r, RigdConfig& c) {
    auto& d = c.rs16;
    r.get("rs16.enabled", d.enabled);
    r.get("rs16.lidar_address", d.lidar_address);
    r.get("rs16.bind_address", d.bind_address);
    r.get("rs16.msop_port", d.msop_port, 1, 65535);
    r.get("rs16.difop_port", d.difop_port, 1, 65535);
    r.get("rs16.ucwp_port", d.ucwp_port, 1, 65535);
    r.get("rs16.rcvbuf_bytes", d.rcvbuf_bytes, 65536, 1 << 30);
    r.get("rs16.stale_after_s", d.stale_after_s, 0.01, 60.0);
    // Bounded well under the staleness and a 100 ms scan (10 Hz at 600 rpm).
    r.get("rs16.batch_period_s", d.batch_period_s, 0.0, 0.05);
    r.get("rs16.sync_device_clock", d.sync_device_clock);
    // The lidar's settings are the rig's ([rig.rs16]): one value for the device and the log.
    d.rpm = static_cast<int>(c.rig.lidar_rpm);
    d.range_resolution_m = c.rig.lidar_range_resolution_m;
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
    r.get(name + ".stale_after_s", d.stale_after_s, 0.005, 60.0);
    r.get(name + ".config_retries", d.config_retries, 1, 1000);
    r.get(name + ".retry_period_s", d.retry_period_s, 0.01, 10.0);
    r.get(name + ".backoff_max_s", d.backoff_max_s, 0.1, 600.0);
    r.get(name + ".reopen_max_s", d.reopen_max_s, 0.01, 60.0);
    if (name == "mti30") r.get(name + ".require_mti10_id", d.require_mti10_id);
    r.get(name + ".sync_device_clock", d.sync_device_clock);
    // The output rate asked of the device is the rig's ([rig.NAME] rate_hz).
    if (const rigspec::ImuCalib* cal = c.rig.imu(name)) d.rate_hz = cal->rate_hz;
    if (d.rate_hz > max_rate_hz)
        r.error(
            "rig." + name + ".rate_hz",
            "the device streams at most " + std::to_string(static_cast<int>(max_rate_hz)) + " Hz");
    // Data a 115200-baud line cannot carry (docs/design.md "Rates": a 54-byte MTi-30 frame at
    // 400 Hz is 216 kbit/s): 10 bits per byte on the wire, 60 bytes a frame with margin.
    if (d.enabled && d.rate_hz * 60.0 * 10.0 > d.baud * 0.9)
        r.error(name + ".baud",
                "baud " + std::to_string(d.baud) + " cannot carry " +
                    std::to_string(static_cast<int>(d.rate_hz)) +
                    " Hz of output: raise the baud rate");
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
    rigspec::read_rig(r, c.rig);
    read_rs16(r, c);
    read_imu(r, "mti30", c.mti30, c, xsens_baud_ok, 400.0);
    read_imu(r, "vn100", c.vn100, c, vn100_baud_ok, 400.0);
    c.saave = rigspec::saave_params_from_rig(c.rig);
    rigspec::read_saave(r, c.saave);
    read_rest(r, c);
    r.check_unknown();
    errors.insert(errors.end(), r.errors().begin(), r.errors().end());
    if (!c.rs16.enabled && !c.mti30.enabled && !c.vn100.enabled)
        errors.push_back(file + ": no device enabled (rs16, mti30, vn100)");
    for (const auto* d : {&c.mti30, &c.vn100})
        if (d->enabled && d->device.empty())
            errors.push_back(file + ": an enabled IMU needs a 'device' path");
    for (const auto& p : c.rig.validate()) errors.push_back(file + ": rig: " + p);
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
