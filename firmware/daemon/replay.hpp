// rigd's replay of a run folder (docs/rigd.md "Replay"): the captures a rig's sensors sent
// (rs16.pcap, mti30.cap, vn100.cap, each datagram or USB read with its receive stamp) read into
// one stream by receive stamp, fed through replay_daemon (daemon/rigd.hpp), the messages written
// in order into an LCM log: the log rigd would have written, byte for byte the same each time.
#pragma once

#include <string>
#include <vector>

#include "daemon/config.hpp"
#include "daemon/log_writer.hpp"
#include "daemon/rigd.hpp"

namespace lcm {
class LogFile;
}

namespace tumble::rigd {

// A run folder's captures. A missing capture of an enabled sensor, or one that does not read,
// is an error (naming the file and the byte offset); a capture cut short is a warning and its
// whole records are kept; datagrams that are neither MSOP nor DIFOP are left out and counted.
struct ReplayInput {
    std::vector<ReplayEvent> events;  // by receive stamp (stable: capture order on ties)
    std::vector<std::string> warnings;
    uint64_t other_datagrams = 0;
};
bool load_replay_input(const std::string& run_dir,
                       const RigdConfig& cfg,
                       ReplayInput& out,
                       std::string& error);

// Writes every event, in the order given, into an LCM log file (the replay's sink).
class LcmFileSink final : public LogSink {
  public:
    explicit LcmFileSink(const std::string& path);
    ~LcmFileSink() override;
    bool good() const { return good_; }
    bool submit(std::string_view channel,
                int64_t timestamp_us,
                std::span<const uint8_t> data) override;
    uint64_t events() const { return events_; }

  private:
    std::unique_ptr<lcm::LogFile> file_;
    bool good_ = false;
    uint64_t events_ = 0;
};

struct ReplayResult {
    ReplayStats stats;
    std::vector<std::string> warnings;
    uint64_t other_datagrams = 0;
};

// The run folder's captures through rigd configured by `config_path` into `out_lcm`. False
// with `error` (the file and what) when something cannot be read or written.
bool replay_run_folder(const std::string& run_dir,
                       const std::string& config_path,
                       const std::string& out_lcm,
                       ReplayResult& result,
                       std::string& error);

}  // namespace tumble::rigd
