// The replay engine: one thread, one poll loop. Recorded pieces leave at their recorded pace
// times --rate (or as fast as the readers take them), the emulators answer the hosts, the
// fault injectors decide per unit and per window. Everything is counted for the summary.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "emulate/fault_plan.hpp"
#include "emulate/replay_source.hpp"
#include "rs16/constants.hpp"

namespace tumble::rigreplay {

struct SerialOptions {
    std::string link;                 // pty symlink the host opens
    std::string port;                 // or a real serial port (bench)
    uint32_t baud_bps = 115200;       // the device's rate at power-up
    uint32_t device_id = 0x03680042;  // MTi only
    double source_rate_hz = 100.0;    // rate of the recorded samples (for decimation)
    bool enabled() const { return !link.empty() || !port.empty(); }
};

struct Rs16Options {
    std::string dest_address = "127.0.0.1";
    uint16_t msop_port = rs16::kMsopPort;
    uint16_t difop_port = rs16::kDifopPort;
    std::string source_address;  // bind the senders (and the UCWP listener) here; empty: any
    uint16_t ucwp_port = 7789;   // where the fake listens for UCWP (rigd's ucwp_port)
    uint16_t rpm = 600;          // state before a recorded DIFOP (and of synthesised ones)
    rs16::ReturnMode return_mode = rs16::ReturnMode::kStrongest;
};

struct Options {
    double rate = 1.0;  // 0: as fast as the readers take it
    double start_delay_s = 0.0;
    double linger_s = 0.0;
    bool bench = false;
    bool quiet = false;
    std::string fault_log;
    std::string out_dir;
    std::vector<emulate::FaultSpec> faults;
    Rs16Options rs16;
    SerialOptions mti30, vn100;
};

struct Inputs {
    // File contents (kept alive for the views below).
    std::vector<std::shared_ptr<std::vector<uint8_t>>> files;
    std::vector<emulate::Rs16Datagram> rs16;
    std::vector<emulate::TimedBytes> mti30, vn100;
};

// Runs the replay; returns the process exit code. The summary goes to stderr (and out_dir).
int run_replay(const Options& opt, const Inputs& in);

}  // namespace tumble::rigreplay
