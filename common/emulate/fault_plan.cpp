#include "emulate/fault_plan.hpp"

#include <charconv>
#include <cmath>
#include <limits>

namespace tumble::emulate {
namespace {

std::vector<std::string_view> split(std::string_view s, char sep) {
    std::vector<std::string_view> out;
    size_t start = 0;
    for (;;) {
        const size_t p = s.find(sep, start);
        out.push_back(s.substr(start, p == std::string_view::npos ? p : p - start));
        if (p == std::string_view::npos) return out;
        start = p + 1;
    }
}

bool parse_double(std::string_view t, double* v) {
    if (t.empty()) return false;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), *v);
    return r.ec == std::errc() && r.ptr == t.data() + t.size() && std::isfinite(*v);
}

bool parse_u64(std::string_view t, uint64_t* v) {
    if (t.empty()) return false;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), *v);
    return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

std::optional<FaultKind> kind_from(std::string_view k) {
    if (k == "drop") return FaultKind::kDrop;
    if (k == "dup" || k == "duplicate") return FaultKind::kDuplicate;
    if (k == "reorder") return FaultKind::kReorder;
    if (k == "corrupt") return FaultKind::kCorrupt;
    if (k == "stall") return FaultKind::kStall;
    if (k == "unplug") return FaultKind::kUnplug;
    if (k == "mute") return FaultKind::kMute;
    return std::nullopt;
}

std::optional<FaultDevice> device_from(std::string_view d) {
    if (d == "rs16") return FaultDevice::kRs16;
    if (d == "mti30") return FaultDevice::kMti30;
    if (d == "vn100") return FaultDevice::kVn100;
    return std::nullopt;
}

bool is_unit_fault(FaultKind k) {
    return k == FaultKind::kDrop || k == FaultKind::kDuplicate || k == FaultKind::kReorder ||
           k == FaultKind::kCorrupt;
}

std::optional<FaultSpec> fail(std::string* error, std::string_view text, const std::string& why) {
    if (error) *error = "--fault " + std::string(text) + ": " + why;
    return std::nullopt;
}

}  // namespace

const char* fault_kind_name(FaultKind k) {
    switch (k) {
        case FaultKind::kDrop: return "drop";
        case FaultKind::kDuplicate: return "dup";
        case FaultKind::kReorder: return "reorder";
        case FaultKind::kCorrupt: return "corrupt";
        case FaultKind::kStall: return "stall";
        case FaultKind::kUnplug: return "unplug";
        case FaultKind::kMute: return "mute";
    }
    return "?";
}

const char* fault_device_name(FaultDevice d) {
    switch (d) {
        case FaultDevice::kRs16: return "rs16";
        case FaultDevice::kMti30: return "mti30";
        case FaultDevice::kVn100: return "vn100";
    }
    return "?";
}

bool parse_duration_ns(std::string_view t, int64_t* ns) {
    double scale = 1e9;
    if (t.ends_with("ms")) {
        scale = 1e6;
        t.remove_suffix(2);
    } else if (t.ends_with("us")) {
        scale = 1e3;
        t.remove_suffix(2);
    } else if (t.ends_with("s")) {
        t.remove_suffix(1);
    }
    double v = 0;
    if (!parse_double(t, &v) || v < 0 || v * scale > 9e18) return false;
    *ns = std::llround(v * scale);
    return true;
}

std::optional<FaultSpec> parse_fault(std::string_view text, size_t index, std::string* error) {
    const auto parts = split(text, ':');
    if (parts.size() < 2) return fail(error, text, "expected KIND:DEVICE[:key=value]...");
    FaultSpec s;
    s.text = std::string(text);
    s.seed = 1 + index;
    const auto k = kind_from(parts[0]);
    if (!k)
        return fail(error,
                    text,
                    "unknown kind '" + std::string(parts[0]) +
                        "' (drop, dup, reorder, corrupt, stall, unplug, mute)");
    const auto d = device_from(parts[1]);
    if (!d)
        return fail(
            error, text, "unknown device '" + std::string(parts[1]) + "' (rs16, mti30, vn100)");
    s.kind = *k;
    s.device = *d;
    for (size_t i = 2; i < parts.size(); ++i) {
        const size_t eq = parts[i].find('=');
        if (eq == std::string_view::npos)
            return fail(error, text, "expected key=value in '" + std::string(parts[i]) + "'");
        const std::string_view key = parts[i].substr(0, eq), val = parts[i].substr(eq + 1);
        int64_t ns = 0;
        if (key == "rate") {
            if (!parse_double(val, &s.rate) || s.rate <= 0 || s.rate > 1)
                return fail(error, text, "rate must be in (0, 1]");
        } else if (key == "at") {
            if (!parse_duration_ns(val, &ns)) return fail(error, text, "bad time in at=");
            s.at_ns = ns;
        } else if (key == "for") {
            if (!parse_duration_ns(val, &ns) || ns == 0)
                return fail(error, text, "bad duration in for=");
            s.for_ns = ns;
        } else if (key == "count") {
            if (!parse_u64(val, &s.count) || s.count == 0)
                return fail(error, text, "count must be >= 1");
        } else if (key == "seed") {
            if (!parse_u64(val, &s.seed)) return fail(error, text, "bad seed");
        } else {
            return fail(
                error, text, "unknown key '" + std::string(key) + "' (rate, at, for, count, seed)");
        }
    }
    if (s.for_ns && !s.at_ns) return fail(error, text, "for= needs at=");
    if (is_unit_fault(s.kind)) {
        if (s.kind == FaultKind::kReorder && s.device != FaultDevice::kRs16)
            return fail(error, text, "reorder applies to rs16 datagrams only");
        if (s.rate > 0 && s.count > 0) return fail(error, text, "give rate= or count=, not both");
        if (s.count > 0 && (s.for_ns || !s.at_ns))
            return fail(error, text, "count= needs at= and no for=");
        if (s.rate == 0 && !s.at_ns) return fail(error, text, "needs rate= or at=");
        if (s.rate == 0 && !s.for_ns && s.count == 0) s.count = 1;  // at= alone: one unit
    } else {
        if (s.rate > 0 || s.count > 0)
            return fail(error, text, "rate=/count= apply to drop, dup, reorder, corrupt");
        if (s.kind == FaultKind::kUnplug && s.device == FaultDevice::kRs16)
            return fail(error, text, "unplug applies to the serial devices (use stall:rs16)");
        if (s.kind != FaultKind::kMute && (!s.at_ns || !s.for_ns))
            return fail(error, text, "needs at= and for=");
        if (s.kind == FaultKind::kMute && !s.at_ns) s.at_ns = 0;  // mute from the start
    }
    return s;
}

uint64_t FaultInjector::next(uint64_t& x) {
    // splitmix64: small, seedable with any value, good enough to pick units.
    uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

double FaultInjector::uniform(uint64_t& x) {
    return static_cast<double>(next(x) >> 11) * (1.0 / 9007199254740992.0);
}

void FaultInjector::add(const FaultSpec& s) {
    specs_.push_back(s);
    active_.push_back({s, s.seed, 0});
    corrupt_rng_ ^= s.seed * 0xD6E8FEB86659FD93ull;
}

bool FaultInjector::hits(Active& a, int64_t t) {
    const FaultSpec& s = a.spec;
    const bool after = !s.at_ns || t >= *s.at_ns;
    const bool in_window = after && (!s.for_ns || t < *s.at_ns + *s.for_ns);
    if (!in_window) return false;
    if (s.rate > 0) return uniform(a.rng) < s.rate;
    if (s.count > 0) {
        if (a.taken >= s.count) return false;
        ++a.taken;
        return true;
    }
    return true;  // every unit of the window
}

UnitFaults FaultInjector::on_unit(int64_t t_ns) {
    UnitFaults u;
    for (Active& a : active_) {
        if (!is_unit_fault(a.spec.kind) || !hits(a, t_ns)) continue;
        switch (a.spec.kind) {
            case FaultKind::kDrop: u.drop = true; break;
            case FaultKind::kDuplicate: u.duplicate = true; break;
            case FaultKind::kReorder: u.reorder = true; break;
            case FaultKind::kCorrupt: u.corrupt = true; break;
            default: break;
        }
    }
    if (u.drop) u.duplicate = u.reorder = u.corrupt = false;  // nothing left to change
    return u;
}

WindowFaults FaultInjector::window(int64_t t) const {
    WindowFaults w;
    for (const FaultSpec& s : specs_) {
        if (is_unit_fault(s.kind)) continue;
        const bool in = t >= s.at_ns.value_or(0) && (!s.for_ns || t < *s.at_ns + *s.for_ns);
        if (!in) continue;
        w.stalled |= s.kind == FaultKind::kStall;
        w.unplugged |= s.kind == FaultKind::kUnplug;
        w.muted |= s.kind == FaultKind::kMute;
    }
    return w;
}

int64_t FaultInjector::next_edge_ns(int64_t after) const {
    int64_t best = std::numeric_limits<int64_t>::max();
    for (const FaultSpec& s : specs_) {
        if (is_unit_fault(s.kind) || !s.at_ns) continue;
        if (*s.at_ns > after) best = std::min(best, *s.at_ns);
        if (s.for_ns && *s.at_ns + *s.for_ns > after) best = std::min(best, *s.at_ns + *s.for_ns);
    }
    return best;
}

size_t FaultInjector::corrupt(uint8_t* bytes, size_t n) {
    const size_t pos = static_cast<size_t>(next(corrupt_rng_) % n);
    const auto flip = static_cast<uint8_t>(1u + next(corrupt_rng_) % 255u);
    bytes[pos] = static_cast<uint8_t>(bytes[pos] ^ flip);
    return pos;
}

}  // namespace tumble::emulate
