// Readers for the einride/xsens-go golden files of the real MTi-G-710 captures
// (test/data/imu/xsens-mtig710-*/): messages.golden (one frame in hex a line) and
// output.golden (per message, blocks "Name:" followed by indented "Key:value" or "value"
// lines; messages separated by a blank line). Shared by the library and rigdecode tests.
#pragma once

#include <cctype>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "util/hex.hpp"
#include "xbus/mtdata2.hpp"

namespace tumble::xbus::golden {

inline std::string data_dir() { return std::string(TUMBLE_TEST_DATA) + "/imu/"; }

inline std::vector<uint8_t> read_bytes(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

inline std::vector<std::string> read_lines(const std::string& path) {
    std::ifstream f(path);
    std::vector<std::string> out;
    for (std::string l; std::getline(f, l);) out.push_back(l);
    return out;
}

inline std::string to_hex(const uint8_t* p, size_t n) { return tumble::to_hex({p, n}); }

// Names compared the way the golden files spell them: letters and digits only, any case.
inline std::string norm(std::string_view s) {
    std::string o;
    for (char c : s)
        if (std::isalnum(static_cast<unsigned char>(c)))
            o.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    return o;
}

// The decoder field a golden block names ("UTCTime" vs "UtcTime", "GNSSPVTData"), or null.
inline const FieldInfo* field_for_block(const std::string& name) {
    for (const FieldInfo& fi : field_table())
        if (norm(fi.name) == norm(name)) return &fi;
    return nullptr;
}

// One "Name:" block: "EulerAngles(EastNorthUp,Float32)" splits into name "EulerAngles" and
// qualifiers "EastNorthUp,Float32".
struct Block {
    std::string name;
    std::string qualifiers;
    std::vector<std::pair<std::string, std::string>> kv;  // "X:-0.01" lines
    std::vector<std::string> values;                      // bare value lines
};
using Message = std::vector<Block>;

inline std::vector<Message> read_output_golden(const std::string& path) {
    std::vector<Message> msgs;
    Message cur;
    for (const std::string& l : read_lines(path)) {
        if (l.empty()) {
            if (!cur.empty()) msgs.push_back(cur);
            cur.clear();
        } else if (l.rfind("  ", 0) == 0) {
            const std::string v = l.substr(2);
            const auto colon = v.find(':');
            // UTC strings hold colons too: they are bare values.
            if (colon != std::string::npos && cur.back().name != "UTCTime")
                cur.back().kv.emplace_back(v.substr(0, colon), v.substr(colon + 1));
            else
                cur.back().values.push_back(v);
        } else {
            Block b;
            std::string head = l.substr(0, l.size() - 1);  // drop ':'
            const auto paren = head.find('(');
            b.name = head.substr(0, paren);
            if (paren != std::string::npos)
                b.qualifiers = head.substr(paren + 1, head.size() - paren - 2);
            cur.push_back(b);
        }
    }
    if (!cur.empty()) msgs.push_back(cur);
    return msgs;
}

// outputconfig.golden: "Name(qualifiers):" then "  Max" or "  <n> Hz".
struct ConfigLine {
    std::string name;
    uint32_t rate_hz;  // 0xFFFF for "Max"
};
inline std::vector<ConfigLine> read_config_golden(const std::string& path) {
    std::vector<ConfigLine> out;
    for (const std::string& l : read_lines(path)) {
        if (l.empty()) continue;
        if (l.rfind("  ", 0) == 0) {
            const std::string v = l.substr(2);
            out.back().rate_hz = v == "Max" ? 0xFFFFu : static_cast<uint32_t>(std::stoul(v));
        } else {
            const auto paren = l.find('(');
            out.push_back({l.substr(0, std::min(paren, l.size() - 1)), 0});
        }
    }
    return out;
}

// The golden's status strings are the word in binary, MSB first.
inline uint32_t parse_binary(const std::string& s) {
    return static_cast<uint32_t>(std::stoul(s, nullptr, 2));
}

// Golden GNSS PVT keys in payload order.
inline const std::vector<std::string>& pvt_keys() {
    static const std::vector<std::string> k = {
        "ITOW",  "Year", "Month",  "Day",     "Hour",  "Min",     "Sec",
        "Valid", "TAcc", "Nano",   "FixType", "Flags", "NumSV",   "Reserved1",
        "Lon",   "Lat",  "Height", "HMSL",    "HAcc",  "VAcc",    "VelN",
        "VelE",  "VelD", "GSpeed", "HeadMot", "SAcc",  "HeadAcc", "HeadVeh",
        "GDOP",  "PDOP", "TDOP",   "VDOP",    "HDOP",  "NDOP",    "EDOP"};
    return k;
}

struct Capture {
    const char* dir;
    double tolerance;  // per value, see the test comments
};

}  // namespace tumble::xbus::golden
