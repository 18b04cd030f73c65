// The output folder of rigmap (docs/rigmap.md "Outputs"): trajectory.tum, scans.tum, twist.csv
// streamed scan by scan, map.pcd and summary.json at the end.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "pipeline/mapper.hpp"
#include "util/json.hpp"

namespace tumble::rigmap {

struct RunInfo {
    std::string input;  // log path or "live <url>"
    std::string registration;
    bool saave = true;
    double wall_s = 0.0;
    double cpu_s = 0.0;
    long peak_rss_kb = 0;
    bool ok = true;
    std::vector<std::string> log_warnings;
};

class Outputs {
  public:
    ~Outputs();
    /// Creates the folder and opens the streamed files; false with error() on failure.
    bool open(const std::string& dir);
    void scan(const pipeline::ScanReport& r);
    /// map.pcd and summary.json; false with error() on failure.
    bool finish(const pipeline::Mapper& m, const pipeline::Diagnostics& d, const RunInfo& info);
    const std::string& error() const { return error_; }

  private:
    std::string dir_, error_;
    std::FILE* traj_ = nullptr;
    std::FILE* scans_ = nullptr;
    std::FILE* twist_ = nullptr;
    Json scan_json_ = Json::array();  // one object per scan, for summary.json
};

/// One TUM line: t tx ty tz qx qy qz qw.
std::string tum_line(double t_s, const Eigen::Vector3d& p, const Eigen::Quaterniond& q);

}  // namespace tumble::rigmap
