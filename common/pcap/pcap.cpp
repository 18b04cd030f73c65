#include "pcap/pcap.hpp"

#include <algorithm>
#include <cstdint>

#include "util/bytes.hpp"

namespace tumble::pcap {
namespace {

constexpr uint32_t kMagicMicro = 0xA1B2C3D4;
constexpr uint32_t kMagicNano = 0xA1B23C4D;
constexpr uint32_t kBlockShb = 0x0A0D0D0A;
constexpr uint32_t kBlockIdb = 0x00000001;
constexpr uint32_t kBlockPacketObsolete = 0x00000002;
constexpr uint32_t kBlockSpb = 0x00000003;
constexpr uint32_t kBlockEpb = 0x00000006;
constexpr uint32_t kByteOrderMagic = 0x1A2B3C4D;
constexpr size_t kClassicHeader = 24;
constexpr size_t kClassicRecordHeader = 16;
constexpr int64_t kNsPerS = 1000000000;

uint32_t bswap32(uint32_t v) {
    return (v >> 24) | ((v >> 8) & 0xFF00u) | ((v << 8) & 0xFF0000u) | (v << 24);
}

std::string at(size_t offset) { return " at byte " + std::to_string(offset); }

// Timestamp count in `units_per_s` to ns, without overflowing for fine resolutions.
int64_t to_ns(uint64_t ts, uint64_t units_per_s) {
    const uint64_t s = ts / units_per_s, frac = ts % units_per_s;
    uint64_t frac_ns = 0;
    if (units_per_s <= 10000000000ull) {
        frac_ns = frac * 1000000000ull / units_per_s;  // frac * 1e9 < 1e19 fits
    } else {
        frac_ns = static_cast<uint64_t>(static_cast<double>(frac) /
                                        static_cast<double>(units_per_s) * 1e9);
    }
    // Saturate instead of overflowing: a corrupt timestamp past 2262 must not be UB.
    int64_t ns = 0;
    if (s > static_cast<uint64_t>(INT64_MAX / kNsPerS) ||
        __builtin_add_overflow(
            static_cast<int64_t>(s) * kNsPerS, static_cast<int64_t>(frac_ns), &ns))
        return INT64_MAX;
    return ns;
}

int64_t add_offset_s(int64_t ns, int64_t offset_s) {
    int64_t off = 0, out = 0;
    if (__builtin_mul_overflow(offset_s, kNsPerS, &off) || __builtin_add_overflow(ns, off, &out))
        return offset_s < 0 ? INT64_MIN : INT64_MAX;
    return out;
}

size_t pad4(size_t n) { return (n + 3) & ~size_t{3}; }

}  // namespace

Format detect(std::span<const uint8_t> f) {
    if (f.size() < 4) return Format::kUnknown;
    const uint32_t m = load_le32(f.data());
    if (m == kMagicMicro || m == kMagicNano || bswap32(m) == kMagicMicro ||
        bswap32(m) == kMagicNano)
        return Format::kClassic;
    if (m == kBlockShb) return Format::kPcapng;
    return Format::kUnknown;
}

uint16_t Reader::u16(const uint8_t* p) const { return big_endian_ ? load_be16(p) : load_le16(p); }
uint32_t Reader::u32(const uint8_t* p) const { return big_endian_ ? load_be32(p) : load_le32(p); }

ReadStatus Reader::fail(const std::string& what, size_t offset) {
    error_ = what + at(offset);
    pos_ = offset;
    return ReadStatus::kError;
}

bool Reader::open(std::span<const uint8_t> file) {
    file_ = file;
    pos_ = 0;
    error_.clear();
    n_ifaces_ = 0;
    skipped_blocks_ = 0;
    format_ = detect(file);
    if (format_ == Format::kUnknown) {
        error_ = file.size() < 4 ? "file too short for a pcap header" + at(0)
                                 : "not a pcap or pcapng file (bad magic" + at(0) + ")";
        return false;
    }
    if (format_ == Format::kPcapng) return true;  // the SHB is read as the first block
    if (file.size() < kClassicHeader) {
        error_ = "pcap header truncated" + at(file.size());
        return false;
    }
    const uint32_t m = load_le32(file.data());
    big_endian_ = m != kMagicMicro && m != kMagicNano;
    nanos_ = m == kMagicNano || bswap32(m) == kMagicNano;
    const uint16_t major = u16(file.data() + 4);
    if (major != 2) {
        error_ = "unsupported pcap version " + std::to_string(major) + at(4);
        return false;
    }
    link_type_ = u32(file.data() + 20) & 0xFFFFu;  // upper bits: FCS flags
    pos_ = kClassicHeader;
    return true;
}

ReadStatus Reader::next(Packet& out) {
    if (format_ == Format::kClassic) return next_classic(out);
    if (format_ == Format::kPcapng) return next_pcapng(out);
    return ReadStatus::kError;
}

ReadStatus Reader::next_classic(Packet& out) {
    const size_t rec = pos_;
    if (rec == file_.size()) return ReadStatus::kEnd;
    if (file_.size() - rec < kClassicRecordHeader) {
        error_ = "record header truncated" + at(rec);
        return ReadStatus::kTruncated;
    }
    const uint8_t* h = file_.data() + rec;
    const uint32_t caplen = u32(h + 8);
    if (caplen > kMaxCaplen)
        return fail(
            "record caplen " + std::to_string(caplen) + " exceeds " + std::to_string(kMaxCaplen),
            rec);
    if (file_.size() - rec - kClassicRecordHeader < caplen) {
        error_ = "record data truncated" + at(rec);
        return ReadStatus::kTruncated;
    }
    const uint64_t frac = u32(h + 4);
    out.ts_ns = int64_t{u32(h)} * kNsPerS + static_cast<int64_t>(nanos_ ? frac : frac * 1000);
    out.has_ts = true;
    out.link_type = link_type_;
    out.interface_id = 0;
    out.orig_len = u32(h + 12);
    out.data = file_.subspan(rec + kClassicRecordHeader, caplen);
    out.offset = rec;
    pos_ = rec + kClassicRecordHeader + caplen;
    return ReadStatus::kOk;
}

bool Reader::read_shb(size_t blk, size_t block_len) {
    if (block_len < 28) {
        fail("section header block too short", blk);
        return false;
    }
    const uint16_t major = u16(file_.data() + blk + 12);
    if (major != 1) {
        fail("unsupported pcapng version " + std::to_string(major), blk + 12);
        return false;
    }
    n_ifaces_ = 0;  // interface ids are per section
    return true;
}

bool Reader::read_idb(size_t blk, std::span<const uint8_t> body) {
    if (body.size() < 8) {
        fail("interface description block too short", blk);
        return false;
    }
    if (n_ifaces_ == kMaxInterfaces) {
        fail("more than " + std::to_string(kMaxInterfaces) + " interfaces", blk);
        return false;
    }
    Interface ifc;
    ifc.link_type = u16(body.data());
    ifc.snaplen = u32(body.data() + 4);
    size_t o = 8;
    while (o + 4 <= body.size()) {
        const uint16_t code = u16(body.data() + o);
        const size_t len = u16(body.data() + o + 2);
        if (code == 0) break;  // opt_endofopt
        if (o + 4 + len > body.size()) {
            fail("interface option overruns its block", blk + 8 + o);
            return false;
        }
        const uint8_t* v = body.data() + o + 4;
        if (code == 9 && len >= 1) {  // if_tsresol
            const unsigned e = v[0] & 0x7Fu;
            if ((v[0] & 0x80u) ? e > 63 : e > 19) {
                fail("unsupported if_tsresol " + std::to_string(v[0]), blk + 8 + o);
                return false;
            }
            uint64_t u = 1;
            for (unsigned i = 0; i < e; ++i) u *= (v[0] & 0x80u) ? 2 : 10;
            ifc.units_per_s = u;
        } else if (code == 14 && len >= 8) {  // if_tsoffset, seconds
            const uint64_t hi = u32(v), lo = u32(v + 4);
            ifc.offset_s = static_cast<int64_t>(big_endian_ ? (hi << 32) | lo : (lo << 32) | hi);
        }
        o += 4 + pad4(len);
    }
    ifaces_[n_ifaces_++] = ifc;
    return true;
}

ReadStatus Reader::next_pcapng(Packet& out) {
    for (;;) {
        const size_t blk = pos_;
        const size_t left = file_.size() - blk;
        if (left == 0) return ReadStatus::kEnd;
        if (left < 12) {
            error_ = "block header truncated" + at(blk);
            return ReadStatus::kTruncated;
        }
        const uint8_t* p = file_.data() + blk;
        if (load_le32(p) == kBlockShb) {
            // The byte-order magic decides how this section's lengths are read.
            const uint32_t bom = load_le32(p + 8);
            if (bom == kByteOrderMagic)
                big_endian_ = false;
            else if (bswap32(bom) == kByteOrderMagic)
                big_endian_ = true;
            else
                return fail("bad pcapng byte-order magic", blk + 8);
        }
        const uint32_t type = u32(p);
        const size_t len = u32(p + 4);
        if (len < 12 || len % 4 != 0)
            return fail("bad block length " + std::to_string(len), blk + 4);
        if (len > left) {
            error_ = "block truncated" + at(blk);
            return ReadStatus::kTruncated;
        }
        if (u32(p + len - 4) != len) return fail("block trailing length mismatch", blk + len - 4);
        const auto body = file_.subspan(blk + 8, len - 12);
        pos_ = blk + len;
        switch (type) {
            case kBlockShb:
                if (!read_shb(blk, len)) return ReadStatus::kError;
                continue;
            case kBlockIdb:
                if (!read_idb(blk, body)) return ReadStatus::kError;
                continue;
            case kBlockEpb:
            case kBlockPacketObsolete: {
                if (body.size() < 20) return fail("packet block too short", blk);
                const bool epb = type == kBlockEpb;
                const uint32_t ifc = epb ? u32(body.data()) : u16(body.data());
                if (ifc >= n_ifaces_)
                    return fail("packet block names unknown interface " + std::to_string(ifc),
                                blk + 8);
                const uint32_t caplen = u32(body.data() + 12);
                if (caplen > kMaxCaplen || caplen > body.size() - 20)
                    return fail("packet caplen " + std::to_string(caplen) + " exceeds its block",
                                blk + 20);
                const Interface& i = ifaces_[ifc];
                const uint64_t ts = (uint64_t{u32(body.data() + 4)} << 32) | u32(body.data() + 8);
                out.ts_ns = add_offset_s(to_ns(ts, i.units_per_s), i.offset_s);
                out.has_ts = true;
                out.link_type = i.link_type;
                out.interface_id = ifc;
                out.orig_len = u32(body.data() + 16);
                out.data = body.subspan(20, caplen);
                out.offset = blk;
                return ReadStatus::kOk;
            }
            case kBlockSpb: {
                if (body.size() < 4) return fail("simple packet block too short", blk);
                if (n_ifaces_ == 0) return fail("simple packet block before any interface", blk);
                const Interface& i = ifaces_[0];
                out.orig_len = u32(body.data());
                size_t caplen = std::min<size_t>(out.orig_len, body.size() - 4);
                if (i.snaplen) caplen = std::min<size_t>(caplen, i.snaplen);
                out.ts_ns = 0;
                out.has_ts = false;
                out.link_type = i.link_type;
                out.interface_id = 0;
                out.data = body.subspan(4, caplen);
                out.offset = blk;
                return ReadStatus::kOk;
            }
            default:
                ++skipped_blocks_;  // name resolution, statistics, custom, ...
                continue;
        }
    }
}

Writer::Writer(TimeResolution res, uint32_t link_type, uint32_t snaplen)
    : res_(res), snaplen_(snaplen) {
    buf_.resize(kClassicHeader);
    uint8_t* h = buf_.data();
    store_le32(h, res == TimeResolution::kNano ? kMagicNano : kMagicMicro);
    store_le16(h + 4, 2);
    store_le16(h + 6, 4);
    store_le32(h + 8, 0);   // thiszone
    store_le32(h + 12, 0);  // sigfigs
    store_le32(h + 16, snaplen);
    store_le32(h + 20, link_type);
}

void Writer::append(int64_t ts_ns, std::span<const uint8_t> frame) {
    int64_t s = ts_ns / kNsPerS, ns = ts_ns % kNsPerS;
    if (ns < 0) {
        ns += kNsPerS;
        --s;
    }
    const auto caplen = static_cast<uint32_t>(std::min<size_t>(frame.size(), snaplen_));
    const size_t rec = buf_.size();
    buf_.resize(rec + kClassicRecordHeader + caplen);
    uint8_t* h = buf_.data() + rec;
    store_le32(h, static_cast<uint32_t>(s));
    store_le32(h + 4, static_cast<uint32_t>(res_ == TimeResolution::kNano ? ns : ns / 1000));
    store_le32(h + 8, caplen);
    store_le32(h + 12, static_cast<uint32_t>(frame.size()));
    std::copy_n(frame.begin(), caplen, h + kClassicRecordHeader);
}

void Writer::append_udp(int64_t ts_ns, const UdpFrameSpec& spec, std::span<const uint8_t> payload) {
    frame_.resize(udp_frame_bytes(payload.size(), spec.vlan_id >= 0));
    const size_t n = build_udp_frame(spec, payload, frame_);
    append(ts_ns, std::span<const uint8_t>(frame_.data(), n));
}

}  // namespace tumble::pcap
