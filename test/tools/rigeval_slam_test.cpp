// rigeval slam (tools/rigeval/slam.py, docs/slam-evaluation.md): runs the Python unittest file
// beside this one, one test class per case, so CTest (label tools) reports each metric's
// hand-made check and the --quick end-to-end path separately.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

struct Result {
    int status = -1;
    std::string output;
};

Result run(const std::string& cmd) {
    Result r;
    std::FILE* p = popen((cmd + " 2>&1").c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf{};
    size_t n = 0;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
    r.status = pclose(p);
    return r;
}

const char* kPython = "/usr/bin/python3";  // Debian's, with numpy, scipy, matplotlib, yaml

bool python_ready(std::string& why) {
    const Result r = run(std::string(kPython) + " -c 'import numpy, scipy, matplotlib, yaml'");
    why = r.output;
    return r.status == 0;
}

void run_class(const std::string& cls) {
    std::string why;
    if (!python_ready(why))
        GTEST_SKIP() << "Debian python3 with numpy/scipy/matplotlib/yaml: " << why;
    const std::string script = std::string(TUMBLE_TEST_DATA) + "/../tools/rigeval_slam_test.py";
    const Result r = run("TUMBLE_BINARY_DIR='" + std::string(TUMBLE_BINARY_DIR) + "' " + kPython +
                         " '" + script + "' -v " + cls);
    ASSERT_EQ(r.status, 0) << r.output;
    // unittest prints "OK (skipped=N)" when a case skipped itself (e.g. rigmap not built).
    if (r.output.find("skipped") != std::string::npos) GTEST_SKIP() << r.output;
}

TEST(RigevalSlam, StartToEndErrorOfAKnownTransform) { run_class("StartEnd"); }
TEST(RigevalSlam, MapOverlapWithAKnownOutlierFraction) { run_class("MapOverlap"); }
TEST(RigevalSlam, BoundarySpeedErrorOfAKnownJump) { run_class("BoundarySpeed"); }
TEST(RigevalSlam, Helpers) { run_class("Helpers"); }
TEST(RigevalSlam, ScanMotionOfKnownSpins) { run_class("ScanMotion"); }
TEST(RigevalSlam, KissIcpPassesThePositiveControl) { run_class("PositiveControl"); }
TEST(RigevalSlam, QuickPathEndToEnd) { run_class("QuickPath"); }

}  // namespace
