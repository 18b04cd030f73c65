// The faults rigreplay injects (docs/rigreplay.md "Faults"), parsed from the command line and
// decided per unit (an RS-16 datagram, or one write of a serial device: a frame, a reply)
// from a seeded generator, so a run with the same faults and seed fails the same way. No I/O.
//
//   --fault KIND:DEVICE[:key=value]...
//   KIND    drop | dup | reorder | corrupt | stall | unplug | mute
//   DEVICE  rs16 | mti30 | vn100
//   keys    rate=P      probability per unit (0..1)
//           at=T        start (replay time: 3s, 250ms, 1.5 = seconds)
//           for=D       length of the window from `at`
//           count=N     with `at` and no `for`: the first N units at or after `at` (default 1)
//           seed=S      generator seed (default: 1 + the fault's index on the command line)
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tumble::emulate {

enum class FaultKind : uint8_t { kDrop, kDuplicate, kReorder, kCorrupt, kStall, kUnplug, kMute };
enum class FaultDevice : uint8_t { kRs16 = 0, kMti30 = 1, kVn100 = 2 };
inline constexpr int kFaultDevices = 3;

const char* fault_kind_name(FaultKind k);
const char* fault_device_name(FaultDevice d);

struct FaultSpec {
    FaultKind kind = FaultKind::kDrop;
    FaultDevice device = FaultDevice::kRs16;
    double rate = 0.0;              // per-unit probability (0: not a rate fault)
    std::optional<int64_t> at_ns;   // window start on the replay clock
    std::optional<int64_t> for_ns;  // window length (absent: open-ended or count)
    uint64_t count = 0;             // units from `at` (0: not a count fault)
    uint64_t seed = 0;
    std::string text;  // as given, for the log
};

// Parses one --fault argument; `index` is its position (for the default seed). On failure
// returns nullopt and sets *error to a message naming the bad part.
std::optional<FaultSpec> parse_fault(std::string_view text, size_t index, std::string* error);
// "3s", "250ms", "20us", "1.5" (seconds) into ns; false if malformed or negative.
bool parse_duration_ns(std::string_view text, int64_t* ns);

// What the per-unit faults decided for one unit.
struct UnitFaults {
    bool drop = false;
    bool duplicate = false;
    bool reorder = false;  // hold this unit back and send it after the next one
    bool corrupt = false;
    bool any() const { return drop || duplicate || reorder || corrupt; }
};

// Window faults (stall, unplug, mute) as a state at a time.
struct WindowFaults {
    bool stalled = false;
    bool unplugged = false;
    bool muted = false;
};

// All faults of one device.
class FaultInjector {
  public:
    void add(const FaultSpec& s);
    // Decides the per-unit faults for the next unit at replay time t_ns (call once per unit,
    // in order: count faults count units).
    UnitFaults on_unit(int64_t t_ns);
    WindowFaults window(int64_t t_ns) const;
    // The window edges (start and end of each stall/unplug/mute) after `after_ns`, for the
    // event loop's timer; INT64_MAX if none.
    int64_t next_edge_ns(int64_t after_ns) const;
    // Flips one byte of `bytes` (XOR with a non-zero value) at a random position; returns
    // the position (bytes must not be empty).
    size_t corrupt(uint8_t* bytes, size_t n);
    const std::vector<FaultSpec>& specs() const { return specs_; }
    bool empty() const { return specs_.empty(); }

  private:
    struct Active {
        FaultSpec spec;
        uint64_t rng;
        uint64_t taken = 0;  // units hit by a count fault
    };
    static uint64_t next(uint64_t& state);
    static double uniform(uint64_t& state);
    bool hits(Active& a, int64_t t_ns);

    std::vector<FaultSpec> specs_;
    std::vector<Active> active_;
    uint64_t corrupt_rng_ = 0x9E3779B97F4A7C15ull;
};

}  // namespace tumble::emulate
