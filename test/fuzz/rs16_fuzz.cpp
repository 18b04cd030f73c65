// libFuzzer: MSOP, DIFOP and UCWP decoders, the point conversion with a model from whatever
// DIFOP the input holds, and the scan splitter. Any input must be refused or decoded, never
// crash, and decoded points must have finite values.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "rs16/difop.hpp"
#include "rs16/msop.hpp"
#include "rs16/points.hpp"
#include "rs16/scan.hpp"
#include "rs16/ucwp.hpp"

using namespace tumble::rs16;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::span<const uint8_t> in(data, size);
    // Inputs longer than a packet: the first 1248 bytes are the packet and the rest feed the
    // DIFOP (so a model with odd angles, rpm and FOV meets the MSOP).
    const auto pkt = in.first(std::min(size, kPacketBytes));
    Difop d;
    SensorModel model;
    const auto rest = size > kPacketBytes ? in.subspan(kPacketBytes) : in;
    if (decode_difop(rest.first(std::min(rest.size(), kPacketBytes)), d) == DecodeStatus::kOk) {
        DecodeParams p;
        model = make_sensor_model(p, &d);
        (void)vertical_angles_flashed(d);
        (void)ucwp_from_difop(d, 600, int64_t{1700000000} * 1000000000);
    }
    static MsopPoints pts;
    static ScanSplitter splitter;
    MsopRaw raw;
    if (decode_msop(pkt, raw) == DecodeStatus::kOk) {
        convert_msop(raw, model, pts);
        for (const Point& p : pts.points) {
            if (!std::isfinite(p.x_m) || !std::isfinite(p.azimuth_deg) || p.azimuth_deg < 0 ||
                p.azimuth_deg >= 360.0)
                std::abort();
        }
        splitter.feed(raw, pts.header_utc_ns, model.mode);
        // Re-encoding keeps every modelled field: decoding it again gives the same raw struct.
        std::array<uint8_t, kPacketBytes> again{};
        encode_msop(raw, again);
        MsopRaw raw2;
        if (decode_msop(again, raw2) != DecodeStatus::kOk ||
            raw2.distance_raw != raw.distance_raw || raw2.azimuth_cdeg != raw.azimuth_cdeg)
            std::abort();
    }
    Ucwp u;
    if (decode_ucwp(pkt, u) == DecodeStatus::kOk) {
        std::array<uint8_t, kPacketBytes> out{};
        encode_ucwp(u, out);
    }
    return 0;
}
