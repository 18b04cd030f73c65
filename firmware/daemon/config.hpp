// rigd's configuration: plain structs with defaults and units. The TOML file is read and
// checked only at the edge (load_config); the rest of rigd sees these structs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rig/rig.hpp"
#include "saave/params.hpp"

namespace tumble::rigd {

struct Rs16Config {
    bool enabled = true;
    std::string lidar_address = "192.168.1.200";  // source address accepted (rs16.md §4.3)
    std::string bind_address = "0.0.0.0";
    int msop_port = 6699;  // docs/protocols/rs16.md §1
    int difop_port = 7788;
    int ucwp_port = 7788;             // not confirmed by the spec (§4.2, §6)
    int rpm = 600;                    // 300, 600 or 1200; 0: leave as it is
    double range_resolution_m = 0.0;  // 0: from DIFOP (docs/protocols/rs16.md §1.3)
    int rcvbuf_bytes = 8 << 20;       // SO_RCVBUF request
    double stale_after_s = 0.5;       // no MSOP for this long: stale
    // MSOP is read at most this often, in batches (recvmmsg): one loop wake-up per period
    // instead of one per datagram. Costs up to this much publish delay, not stamp accuracy
    // (the kernel stamps receipt). 0: read every datagram as it comes.
    double batch_period_s = 0.01;
    // t_ns from the header time through the passive sync filter (docs/rigd.md "Times"); false:
    // from the receive stamp alone, less the known delays (the paper's rig, §5: "timestamped
    // upon reception").
    bool sync_device_clock = true;
};

struct ImuDeviceConfig {
    bool enabled = true;
    std::string device;         // serial device path, e.g. /dev/serial/by-id/...
    int baud = 115200;          // line rate used for streaming
    int initial_baud = 115200;  // rate the device answers at power-up (factory default)
    double rate_hz = 100.0;     // output rate asked of the device
    double stale_after_s = 0.2;
    int config_retries = 10;      // GoToConfig / register write attempts before backing off
    double retry_period_s = 0.2;  // xbus.md and vn100.md §4: about 200 ms a try
    double backoff_max_s = 5.0;   // configuration back-off ceiling (no answer)
    // Reopen attempts of a lost port: bounded so a replugged device streams again within
    // about this long of its return (an open() of a missing path costs nothing).
    double reopen_max_s = 0.5;
    // MTi-30 only: accept only MTi 10-series device ids (docs/protocols/xbus.md §1.3). Off to drive
    // another Xsens family speaking the same Xbus (the MTi-G-710 of the test captures).
    bool require_mti10_id = true;
    // As Rs16Config::sync_device_clock: the device time through the sync filter, or false for
    // the receive stamp alone.
    bool sync_device_clock = true;
};

struct LcmConfig {
    std::string url = "udpm://239.255.76.67:7667?ttl=0";
};

struct LogConfig {
    bool enabled = true;
    std::string dir = "/var/lib/rigd/logs";
    int64_t rotate_bytes = 512ll << 20;  // start a new file past this size
    double sync_period_s = 1.0;          // fsync at least this often
};

struct CanConfig {
    bool enabled = false;
    std::string interface = "can0";
};

struct WatchdogConfig {
    bool enabled = true;  // sd_notify WATCHDOG=1 while every enabled sensor is fresh
};

struct RigdConfig {
    rigspec::Rig rig = rigspec::default_rig();
    Rs16Config rs16;
    ImuDeviceConfig mti30{.device = "/dev/ttyUSB0"};
    ImuDeviceConfig vn100{.device = "/dev/ttyUSB1"};
    saave::PipelineParams saave;
    LcmConfig lcm;
    LogConfig log;
    CanConfig can;
    WatchdogConfig watchdog;
    double health_period_s = 1.0;
};

// Baud rates a device accepts (docs/protocols/xbus.md §1.1 for Xsens, docs/protocols/vn100.md §2.1
// for the VN-100).
bool xsens_baud_ok(int baud);
bool vn100_baud_ok(int baud);

// Parses and validates `text` (the contents of `file`, used in messages). Every problem is
// one line "FILE:LINE: key 'a.b': what" in `errors`; the config is usable only when empty.
void parse_config(const std::string& text,
                  const std::string& file,
                  RigdConfig& out,
                  std::vector<std::string>& errors);
// Reads the file, then parse_config. A file that cannot be read is one error line.
void load_config(const std::string& file, RigdConfig& out, std::vector<std::string>& errors);

}  // namespace tumble::rigd
