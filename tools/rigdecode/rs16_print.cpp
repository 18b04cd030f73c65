// rigdecode rs16: RS-16 MSOP/DIFOP/UCWP datagrams of a pcap or pcapng file to JSON lines
// (docs/protocols/rs16.md). A DIFOP sets the angles, resolution, return mode and rpm used for
// the MSOP packets after it; before the first DIFOP the nominal table and 5 mm apply.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "pcap/net.hpp"
#include "pcap/pcap.hpp"
#include "rigdecode.hpp"
#include "rs16/difop.hpp"
#include "rs16/msop.hpp"
#include "rs16/points.hpp"
#include "rs16/scan.hpp"
#include "rs16/ucwp.hpp"
#include "util/hex.hpp"

namespace tumble::rigdecode {
namespace {

using namespace tumble::rs16;

struct Counts {
    uint64_t frames = 0, msop = 0, difop = 0, ucwp = 0, non_rs16 = 0, non_udp = 0;
    uint64_t ip_fragments = 0, checksum_errors = 0, length_errors = 0, points = 0;
};

std::string endpoint(uint32_t ip, uint16_t port) {
    char b[32];
    std::snprintf(b,
                  sizeof b,
                  "%u.%u.%u.%u:%u",
                  ip >> 24,
                  (ip >> 16) & 255u,
                  (ip >> 8) & 255u,
                  ip & 255u,
                  unsigned{port});
    return b;
}

std::string iso_time(const YmdTime& t) {
    char b[40];
    std::snprintf(b,
                  sizeof b,
                  "%04u-%02u-%02uT%02u:%02u:%02u.%03u%03uZ",
                  2000u + t.year_since_2000,
                  unsigned{t.month},
                  unsigned{t.day},
                  unsigned{t.hour},
                  unsigned{t.minute},
                  unsigned{t.second},
                  unsigned{t.millisecond},
                  unsigned{t.microsecond});
    return b;
}

std::string ip_string(const std::array<uint8_t, 4>& a) {
    return std::to_string(a[0]) + "." + std::to_string(a[1]) + "." + std::to_string(a[2]) + "." +
           std::to_string(a[3]);
}

enum class Kind { kMsop, kDifop, kUcwp, kNone };

// §1, §4: the first four magic bytes identify the type (the decoders check all eight).
Kind classify(std::span<const uint8_t> p) {
    if (p.size() < 4) return Kind::kNone;
    if (std::equal(kMsopMagic.begin(), kMsopMagic.begin() + 4, p.begin())) return Kind::kMsop;
    if (std::equal(kDifopMagic.begin(), kDifopMagic.begin() + 4, p.begin())) return Kind::kDifop;
    if (std::equal(kUcwpMagic.begin(), kUcwpMagic.begin() + 4, p.begin())) return Kind::kUcwp;
    return Kind::kNone;
}

const char* kind_name(Kind k) {
    switch (k) {
        case Kind::kMsop: return "msop";
        case Kind::kDifop: return "difop";
        case Kind::kUcwp: return "ucwp";
        case Kind::kNone: break;
    }
    return "none";
}

// The per-point line (--points) written by hand: through nlohmann-json (an ordered_json per
// point, json_line) `rigdecode rs16 FILE --points` took 3.0x the time (user 3.2 s against
// 1.07 s for the JsonLine it replaced, 1.65 M points of a 6 s rigsim hrmc run; a reused object
// was still 2.2x in a loop of 1 M points); this path takes 0.7 s. Same keys, order and number
// values as json_line (compact; ".0" on integral doubles as nlohmann prints them; shortest
// round-trip digits, where nlohmann's Grisu2 sometimes prints one more). Only numbers: nothing
// to escape.
class PointLine {
  public:
    void start() { s_.assign(R"({"type":"point")"); }
    void num(const char* key, int64_t v) {
        put_key(key);
        char b[24];
        s_.append(b, std::to_chars(b, b + sizeof b, v).ptr);
    }
    void num(const char* key, double v) {
        put_key(key);
        if (!std::isfinite(v)) {
            s_ += "null";  // as json_line: JSON has no NaN or infinity
            return;
        }
        char b[32];
        char* end = std::to_chars(b, b + sizeof b, v).ptr;
        s_.append(b, end);
        if (std::find_if(b, end, [](char c) { return c == '.' || c == 'e'; }) == end) s_ += ".0";
    }
    const std::string& finish() {
        s_ += "}\n";
        return s_;
    }

  private:
    void put_key(const char* key) {
        s_ += ",\"";
        s_ += key;
        s_ += "\":";
    }
    std::string s_;
};

class Printer {
  public:
    Printer(const Options& opt, std::FILE* out) : opt_(opt), out_(out) {}

    void datagram(const pcap::Packet& pkt, const pcap::UdpDatagram& d) {
        const Kind kind = classify(d.payload);
        if (kind == Kind::kNone) {
            ++c_.non_rs16;
            return;
        }
        head(kind_name(kind), pkt, d);
        if (d.payload.size() != kPacketBytes) {
            ++c_.length_errors;
            line_["error"] = "bad size";
            line_["bytes"] = uint64_t{d.payload.size()};
            emit();
            return;
        }
        DecodeStatus st = DecodeStatus::kOk;
        if (kind == Kind::kMsop) st = msop(pkt, d);
        if (kind == Kind::kDifop) st = difop(d);
        if (kind == Kind::kUcwp) st = ucwp(d);
        if (st != DecodeStatus::kOk) {
            ++c_.checksum_errors;
            line_["error"] = decode_status_name(st);
            emit();
            return;
        }
        ++c_.frames;
        if (kind != Kind::kMsop || !opt_.points) emit();
    }

    void summary(Json& s, const pcap::Reader& r) const {
        s["frames"] = c_.frames;
        s["msop"] = c_.msop;
        s["difop"] = c_.difop;
        s["ucwp"] = c_.ucwp;
        s["non_rs16"] = c_.non_rs16;
        s["non_udp"] = c_.non_udp;
        s["ip_fragments"] = c_.ip_fragments;
        s["checksum_errors"] = c_.checksum_errors;
        s["length_errors"] = c_.length_errors;
        s["resync_bytes"] = uint64_t{0};  // datagrams need no resync
        s["points"] = c_.points;
        s["gaps"] = splitter_.gaps();
        s["missing_packets"] = splitter_.missing_packets();
        s["scans"] = scans_;
        s["time_backsteps"] = splitter_.time_backsteps();
        s["time_jumps"] = splitter_.time_jumps();
        s["skipped_blocks"] = r.skipped_blocks();
    }

    Counts& counts() { return c_; }

  private:
    void head(const char* type, const pcap::Packet& pkt, const pcap::UdpDatagram& d) {
        line_ = Json::object();
        line_["type"] = type;
        if (pkt.has_ts) line_["recv_ns"] = pkt.ts_ns;
        line_["src"] = endpoint(d.src_ip, d.src_port);
        line_["dst"] = endpoint(d.dst_ip, d.dst_port);
    }

    void emit() { std::fprintf(out_, "%s\n", json_line(line_).c_str()); }

    DecodeStatus msop(const pcap::Packet& pkt, const pcap::UdpDatagram& d) {
        const DecodeStatus st = decode_msop(d.payload, raw_);
        if (st != DecodeStatus::kOk) return st;
        ++c_.msop;
        convert_msop(raw_, model_, *pts_);
        const MsopPoints& m = *pts_;
        const SplitResult split = splitter_.feed(raw_, m.header_utc_ns, m.mode);
        scans_ = split.scan_index + 1;
        c_.points += m.n_valid;
        if (opt_.points) {
            points(pkt, m);
            return st;
        }
        if (m.header_utc_ns) {
            line_["header_utc_ns"] = *m.header_utc_ns;
            line_["header_time"] = iso_time(raw_.header_time);
        } else {
            line_["header_time"] = "invalid";
        }
        line_["temperature_c"] = m.temperature_c;
        line_["first_azimuth_deg"] = m.points.front().azimuth_deg;
        line_["last_azimuth_deg"] = m.points.back().azimuth_deg;
        line_["points"] = uint32_t{m.n_valid};
        line_["return_mode"] = return_mode_name(m.mode);
        line_["resolution_m"] = model_.range_resolution_m;
        line_["scan"] = split.scan_index;
        line_["new_scan_block"] = int32_t{split.new_scan_block};
        line_["missing_before"] = uint32_t{split.missing_packets};
        if (m.blind_blocks) line_["blind_blocks"] = uint32_t{m.blind_blocks};
        return st;
    }

    void points(const pcap::Packet& pkt, const MsopPoints& m) {
        for (const Point& p : m.points) {
            if (!p.valid) continue;
            PointLine& l = point_;
            l.start();
            if (pkt.has_ts) l.num("recv_ns", pkt.ts_ns);
            // Sensor clock: the header's UTC time of the first firing plus the schedule offset.
            if (m.header_utc_ns) l.num("t_ns", *m.header_utc_ns + p.time_offset_ns);
            l.num("laser", int64_t{p.laser});
            l.num("ring", int64_t{p.ring});
            l.num("azimuth_deg", p.azimuth_deg);
            l.num("range_m", p.range_m);
            l.num("intensity", int64_t{p.intensity});
            l.num("x", p.x_m);
            l.num("y", p.y_m);
            l.num("z", p.z_m);
            l.num("return", int64_t{p.return_index});
            std::fputs(l.finish().c_str(), out_);
        }
    }

    DecodeStatus difop(const pcap::UdpDatagram& d) {
        Difop f;
        const DecodeStatus st = decode_difop(d.payload, f);
        if (st != DecodeStatus::kOk) return st;
        ++c_.difop;
        model_ = make_sensor_model(params_, &f);  // applies to every later MSOP
        const EthConfig e = eth(f);
        line_["rpm"] = difop_rpm(f);
        line_["mot_spd"] = uint32_t{f.mot_spd_rpm};
        line_["cur_rpm"] = uint32_t{f.cur_rpm};
        line_["fov_start_deg"] = f.fov_start_cdeg * 0.01;
        line_["fov_end_deg"] = f.fov_end_cdeg * 0.01;
        line_["motor_phase_deg"] = uint32_t{f.motor_phase_deg};
        line_["top_firmware"] = to_hex(f.top_frm);
        line_["bottom_firmware"] = to_hex(f.bot_frm);
        line_["serial"] = to_hex(f.serial);
        line_["return_mode"] = return_mode_name(model_.mode);
        line_["resolution_m"] = model_.range_resolution_m;
        line_["lidar_ip"] = ip_string(e.lidar_ip);
        line_["dest_ip"] = ip_string(e.dest_ip);
        line_["mac"] = to_hex(e.mac);
        line_["ports"] = json_array(std::span<const uint16_t>(e.ports));
        line_["angles_flashed"] = model_.angles.calibrated;
        line_["vertical_angles_deg"] =
            json_array(std::span<const double>(model_.angles.elevation_deg));
        const auto t = ymd_to_utc_ns(f.utc_time);
        if (t) {
            line_["utc_ns"] = *t;
            line_["utc_time"] = iso_time(f.utc_time);
        }
        return st;
    }

    DecodeStatus ucwp(const pcap::UdpDatagram& d) {
        Ucwp u;
        const DecodeStatus st = decode_ucwp(d.payload, u);
        if (st != DecodeStatus::kOk) return st;
        ++c_.ucwp;
        const EthConfig e = parse_eth(u.eth_raw);
        line_["rpm"] = uint32_t{u.rpm};
        line_["rpm_legal"] = is_legal_rpm(u.rpm);
        line_["lidar_ip"] = ip_string(e.lidar_ip);
        line_["dest_ip"] = ip_string(e.dest_ip);
        line_["ports"] = json_array(std::span<const uint16_t>(e.ports));
        line_["fov_start_deg"] = u.fov_start_cdeg * 0.01;
        line_["fov_end_deg"] = u.fov_end_cdeg * 0.01;
        line_["motor_phase_deg"] = uint32_t{u.motor_phase_deg};
        if (u.time) line_["time"] = iso_time(*u.time);
        return st;
    }

    const Options& opt_;
    std::FILE* out_;
    DecodeParams params_;
    SensorModel model_ = make_sensor_model(params_);
    ScanSplitter splitter_;
    uint64_t scans_ = 0;
    MsopRaw raw_;
    std::unique_ptr<MsopPoints> pts_ = std::make_unique<MsopPoints>();
    Json line_;
    PointLine point_;
    Counts c_;
};

}  // namespace

int decode_rs16(std::span<const uint8_t> file,
                const Options& opt,
                std::FILE* out,
                Json& summary,
                std::string& error) {
    pcap::Reader reader;
    if (!reader.open(file)) {
        error = reader.error();
        return 1;
    }
    Printer printer(opt, out);
    pcap::Packet pkt;
    for (;;) {
        const pcap::ReadStatus st = reader.next(pkt);
        if (st == pcap::ReadStatus::kEnd) break;
        if (st == pcap::ReadStatus::kTruncated) {
            // A capture cut short keeps every whole record before the cut.
            std::fprintf(stderr, "rigdecode: warning: %s\n", reader.error().c_str());
            summary["warning"] = reader.error();
            break;
        }
        if (st == pcap::ReadStatus::kError) {
            error = reader.error();
            return 1;
        }
        pcap::UdpDatagram d;
        const pcap::NetStatus ns = pcap::parse_udp(pkt.link_type, pkt.data, d);
        if (ns == pcap::NetStatus::kFragment) ++printer.counts().ip_fragments;
        if (ns != pcap::NetStatus::kOk) {
            ++printer.counts().non_udp;
            continue;
        }
        printer.datagram(pkt, d);
    }
    summary["format"] = reader.format() == pcap::Format::kPcapng ? "pcapng" : "pcap";
    printer.summary(summary, reader);
    return 0;
}

}  // namespace tumble::rigdecode
