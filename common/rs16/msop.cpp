#include "rs16/msop.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "util/bytes.hpp"

namespace tumble::rs16 {

namespace {

// The largest azimuth step from one block to the next [0.01°]: 1200 rpm moves 0.8° a block in
// single-return mode (0.4° a sequence, rs16.md §2.2), 600 rpm 0.4°; with room for timing jitter.
constexpr int kMaxBlockStep = 300;

// Size, magic and tail; then each block's flag and azimuth, handed to `block` with its records.
template <typename Block>
DecodeStatus scan_msop(std::span<const uint8_t> b, Block&& block) {
    if (b.size() != kPacketBytes) return DecodeStatus::kBadSize;
    if (!std::equal(kMsopMagic.begin(), kMsopMagic.end(), b.begin()))
        return DecodeStatus::kBadMagic;
    if (b[kPacketBytes - 2] != 0x00 || b[kPacketBytes - 1] != 0xFF) return DecodeStatus::kBadTail;
    uint16_t prev_az = 0;
    for (size_t blk = 0; blk < kBlocks; ++blk) {
        const uint8_t* q = b.data() + kHeaderBytes + kBlockBytes * blk;
        if (q[0] != 0xFF || q[1] != 0xEE) return DecodeStatus::kBadBlockFlag;
        const uint16_t az = load_be16(q + 2);
        if (az >= 36000) return DecodeStatus::kBadAzimuth;
        // The head turns one way at a steady rate: each block's azimuth follows the one before
        // by 0 (the dual-return pair) to kMaxBlockStep (rs16.md §2.2). A damaged azimuth byte
        // breaks that with a neighbour, which would otherwise split a scan where none ends.
        if (blk > 0 && (az + 36000 - prev_az) % 36000 > kMaxBlockStep)
            return DecodeStatus::kBadAzimuth;
        prev_az = az;
        block(blk, az, q + 4);
    }
    return DecodeStatus::kOk;
}

}  // namespace

DecodeStatus decode_msop(std::span<const uint8_t> b, MsopRaw& out) {
    const DecodeStatus st = scan_msop(b, [&](size_t blk, uint16_t az, const uint8_t* q) {
        out.azimuth_cdeg[blk] = az;
        for (size_t r = 0; r < kRecordsPerBlock; ++r, q += 3) {
            out.distance_raw[blk][r] = load_be16(q);
            out.intensity[blk][r] = q[2];
        }
    });
    if (st != DecodeStatus::kOk) return st;
    const uint8_t* p = b.data();
    out.header_time = load_ymd(p + 20);
    out.model_byte = p[30];
    out.temp_lo = p[38];
    out.temp_hi = p[39];
    std::copy_n(p + kTailOffset, 4, out.tail_reserved.begin());
    return DecodeStatus::kOk;
}

DecodeStatus check_msop(std::span<const uint8_t> b, YmdTime& header_time) {
    const DecodeStatus st = scan_msop(b, [](size_t, uint16_t, const uint8_t*) {});
    if (st == DecodeStatus::kOk) header_time = load_ymd(b.data() + 20);
    return st;
}

void encode_msop(const MsopRaw& raw, std::span<uint8_t, kPacketBytes> out) {
    uint8_t* p = out.data();
    std::memset(p, 0, kPacketBytes);
    std::copy(kMsopMagic.begin(), kMsopMagic.end(), p);
    store_ymd(p + 20, raw.header_time);
    p[30] = raw.model_byte;
    p[38] = raw.temp_lo;
    p[39] = raw.temp_hi;
    for (size_t blk = 0; blk < kBlocks; ++blk) {
        uint8_t* q = p + kHeaderBytes + kBlockBytes * blk;
        q[0] = 0xFF;
        q[1] = 0xEE;
        store_be16(q + 2, raw.azimuth_cdeg[blk]);
        q += 4;
        for (size_t r = 0; r < kRecordsPerBlock; ++r, q += 3) {
            store_be16(q, raw.distance_raw[blk][r]);
            q[2] = raw.intensity[blk][r];
        }
    }
    std::copy(raw.tail_reserved.begin(), raw.tail_reserved.end(), p + kTailOffset);
    p[kPacketBytes - 2] = 0x00;
    p[kPacketBytes - 1] = 0xFF;
}

double temperature_c(uint8_t b38, uint8_t b39) {
    const unsigned mag = ((unsigned{b39} & 0x7Fu) << 5) | (unsigned{b38} >> 3);
    const double c = static_cast<double>(mag) * 0.0625;
    return (b39 & 0x80u) ? -c : c;
}

void store_temperature(double celsius, uint8_t& b38, uint8_t& b39) {
    const long mag = std::min(std::lround(std::abs(celsius) / 0.0625), 0xFFFL);
    const auto m = static_cast<unsigned>(mag);
    b38 = static_cast<uint8_t>((m & 0x1Fu) << 3);
    b39 = static_cast<uint8_t>(((m >> 5) & 0x7Fu) | (celsius < 0 ? 0x80u : 0u));
}

namespace {

uint16_t quantise_range(double range_m, double resolution_m) {
    if (!(range_m > 0.0)) return 0;
    const double q = std::round(range_m / resolution_m);
    return static_cast<uint16_t>(std::clamp(q, 0.0, 65535.0));
}

}  // namespace

MsopRaw build_msop(const MsopBuildInput& in) {
    MsopRaw raw;
    const auto t = utc_ns_to_ymd(in.header_utc_ns);
    raw.header_time = t ? *t : YmdTime{};
    store_temperature(in.temperature_c, raw.temp_lo, raw.temp_hi);
    for (size_t blk = 0; blk < kBlocks; ++blk) {
        const double az =
            std::round(in.start_azimuth_cdeg + in.block_step_cdeg * static_cast<double>(blk));
        const double wrapped = az - 36000.0 * std::floor(az / 36000.0);
        raw.azimuth_cdeg[blk] = static_cast<uint16_t>(static_cast<unsigned>(wrapped) % 36000u);
        for (size_t r = 0; r < kRecordsPerBlock; ++r) {
            const size_t laser = r % kLasers;
            const bool second = r >= kLasers;
            double range = 0.0;
            uint8_t inten = 0;
            if (is_dual(in.mode)) {
                range = second ? in.range2_m[blk][laser] : in.range_m[blk][laser];
                inten = second ? in.intensity2[blk][laser] : in.intensity[blk][laser];
            } else {
                const size_t firing = 2 * blk + (second ? 1 : 0);  // §1.2 sequences A, B
                range = in.range_m[firing][laser];
                inten = in.intensity[firing][laser];
            }
            raw.distance_raw[blk][r] = quantise_range(range, in.range_resolution_m);
            raw.intensity[blk][r] = inten;
        }
    }
    return raw;
}

}  // namespace tumble::rs16
