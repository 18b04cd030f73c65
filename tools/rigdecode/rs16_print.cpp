// rigdecode rs16: RS-16 MSOP/DIFOP/UCWP datagrams of a pcap or pcapng file to JSON lines
// (docs/protocols/rs16.md). A DIFOP sets the angles, resolution, return mode and rpm used for
// the MSOP packets after it; before the first DIFOP the nominal table and 5 mm apply.
#include <algorithm>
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
        case Kind::kMsop:
            return "msop";
        case Kind::kDifop:
            return "difop";
        case Kind::kUcwp:
            return "ucwp";
        case Kind::kNone:
            break;
    }
    return "none";
}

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
            line_.str("error", "bad size").num("bytes", uint64_t{d.payload.size()});
            emit();
            return;
        }
        DecodeStatus st = DecodeStatus::kOk;
        if (kind == Kind::kMsop) st = msop(pkt, d);
        if (kind == Kind::kDifop) st = difop(d);
        if (kind == Kind::kUcwp) st = ucwp(d);
        if (st != DecodeStatus::kOk) {
            ++c_.checksum_errors;
            line_.str("error", decode_status_name(st));
            emit();
            return;
        }
        ++c_.frames;
        if (kind != Kind::kMsop || !opt_.points) emit();
    }

    void summary(JsonLine& s, const pcap::Reader& r) const {
        s.num("frames", c_.frames)
            .num("msop", c_.msop)
            .num("difop", c_.difop)
            .num("ucwp", c_.ucwp)
            .num("non_rs16", c_.non_rs16)
            .num("non_udp", c_.non_udp)
            .num("ip_fragments", c_.ip_fragments)
            .num("checksum_errors", c_.checksum_errors)
            .num("length_errors", c_.length_errors)
            .num("resync_bytes", uint64_t{0})  // datagrams need no resync
            .num("points", c_.points)
            .num("gaps", splitter_.gaps())
            .num("missing_packets", splitter_.missing_packets())
            .num("scans", scans_)
            .num("time_backsteps", splitter_.time_backsteps())
            .num("time_jumps", splitter_.time_jumps())
            .num("skipped_blocks", r.skipped_blocks());
    }

    Counts& counts() { return c_; }

  private:
    void head(const char* type, const pcap::Packet& pkt, const pcap::UdpDatagram& d) {
        line_.clear();
        line_.str("type", type);
        if (pkt.has_ts) line_.num("recv_ns", pkt.ts_ns);
        line_.str("src", endpoint(d.src_ip, d.src_port)).str("dst", endpoint(d.dst_ip, d.dst_port));
    }

    void emit() { std::fprintf(out_, "%s\n", line_.finish().c_str()); }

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
            line_.num("header_utc_ns", *m.header_utc_ns)
                .str("header_time", iso_time(raw_.header_time));
        } else {
            line_.str("header_time", "invalid");
        }
        line_.num("temperature_c", m.temperature_c)
            .num("first_azimuth_deg", m.points.front().azimuth_deg)
            .num("last_azimuth_deg", m.points.back().azimuth_deg)
            .num("points", uint32_t{m.n_valid})
            .str("return_mode", return_mode_name(m.mode))
            .num("resolution_m", model_.range_resolution_m)
            .num("scan", split.scan_index)
            .num("new_scan_block", int32_t{split.new_scan_block})
            .num("missing_before", uint32_t{split.missing_packets});
        if (m.blind_blocks) line_.num("blind_blocks", uint32_t{m.blind_blocks});
        return st;
    }

    void points(const pcap::Packet& pkt, const MsopPoints& m) {
        for (const Point& p : m.points) {
            if (!p.valid) continue;
            line_.clear();
            line_.str("type", "point");
            if (pkt.has_ts) line_.num("recv_ns", pkt.ts_ns);
            // Sensor clock: the header's UTC time of the first firing plus the schedule offset.
            if (m.header_utc_ns) line_.num("t_ns", *m.header_utc_ns + p.time_offset_ns);
            line_.num("laser", uint32_t{p.laser})
                .num("ring", uint32_t{p.ring})
                .num("azimuth_deg", p.azimuth_deg)
                .num("range_m", p.range_m)
                .num("intensity", uint32_t{p.intensity})
                .num("x", p.x_m)
                .num("y", p.y_m)
                .num("z", p.z_m)
                .num("return", uint32_t{p.return_index});
            emit();
        }
    }

    DecodeStatus difop(const pcap::UdpDatagram& d) {
        Difop f;
        const DecodeStatus st = decode_difop(d.payload, f);
        if (st != DecodeStatus::kOk) return st;
        ++c_.difop;
        model_ = make_sensor_model(params_, &f);  // applies to every later MSOP
        const EthConfig e = eth(f);
        line_.num("rpm", difop_rpm(f))
            .num("mot_spd", uint32_t{f.mot_spd_rpm})
            .num("cur_rpm", uint32_t{f.cur_rpm})
            .num("fov_start_deg", f.fov_start_cdeg * 0.01)
            .num("fov_end_deg", f.fov_end_cdeg * 0.01)
            .num("motor_phase_deg", uint32_t{f.motor_phase_deg})
            .str("top_firmware", to_hex(f.top_frm))
            .str("bottom_firmware", to_hex(f.bot_frm))
            .str("serial", to_hex(f.serial))
            .str("return_mode", return_mode_name(model_.mode))
            .num("resolution_m", model_.range_resolution_m)
            .str("lidar_ip", ip_string(e.lidar_ip))
            .str("dest_ip", ip_string(e.dest_ip))
            .str("mac", to_hex(e.mac))
            .array("ports", std::span<const uint16_t>(e.ports))
            .boolean("angles_flashed", model_.angles.calibrated)
            .array("vertical_angles_deg", std::span<const double>(model_.angles.elevation_deg));
        const auto t = ymd_to_utc_ns(f.utc_time);
        if (t) line_.num("utc_ns", *t).str("utc_time", iso_time(f.utc_time));
        return st;
    }

    DecodeStatus ucwp(const pcap::UdpDatagram& d) {
        Ucwp u;
        const DecodeStatus st = decode_ucwp(d.payload, u);
        if (st != DecodeStatus::kOk) return st;
        ++c_.ucwp;
        const EthConfig e = parse_eth(u.eth_raw);
        line_.num("rpm", uint32_t{u.rpm})
            .boolean("rpm_legal", is_legal_rpm(u.rpm))
            .str("lidar_ip", ip_string(e.lidar_ip))
            .str("dest_ip", ip_string(e.dest_ip))
            .array("ports", std::span<const uint16_t>(e.ports))
            .num("fov_start_deg", u.fov_start_cdeg * 0.01)
            .num("fov_end_deg", u.fov_end_cdeg * 0.01)
            .num("motor_phase_deg", uint32_t{u.motor_phase_deg});
        if (u.time) line_.str("time", iso_time(*u.time));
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
    JsonLine line_;
    Counts c_;
};

}  // namespace

int decode_rs16(std::span<const uint8_t> file,
                const Options& opt,
                std::FILE* out,
                JsonLine& summary,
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
            summary.str("warning", reader.error());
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
    summary.str("format", reader.format() == pcap::Format::kPcapng ? "pcapng" : "pcap");
    printer.summary(summary, reader);
    return 0;
}

}  // namespace tumble::rigdecode
