// libFuzzer target: the Xbus framer fed the input in reads whose sizes come from the input
// itself, every frame decoded (MTData2 and the configuration payloads). Checks the lexer's
// bookkeeping: every byte is in a frame, dropped, or pending; frames verify and fit the cap.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

using namespace tumble::xbus;

namespace {

void check(bool ok) {
    if (!ok) std::abort();
}

void decode(const FrameView& v, const FramerParams& p) {
    check(v.frame.size() >= 5 && v.payload.size() <= p.max_data_bytes);
    unsigned sum = 0;
    for (size_t i = 1; i < v.frame.size(); ++i) sum += v.frame[i];
    check((sum & 0xFF) == 0);
    switch (v.mid) {
        case mid::kMtData2: {
            MtData2 m;
            size_t at = 0;
            if (decode_mtdata2(v.payload, m, &at) == Mtdata2Status::kOk) {
                // What decodes re-encodes to no more bytes than it came in.
                uint8_t out[4096];
                const size_t n = encode_mtdata2(m, out);
                check(n <= v.payload.size());
                (void)to_imu_sample(m);
            } else {
                check(at < v.payload.size());
            }
            break;
        }
        case mid::kSetOutputConfiguration:
        case mid::kSetOutputConfigurationAck: {
            OutputConfiguration c;
            (void)decode_output_configuration(v.payload, c);
            break;
        }
        case mid::kError: {
            ErrorMessage e;
            (void)decode_error(v.payload, e);
            break;
        }
        default: {
            uint64_t id = 0;
            uint32_t bps = 0;
            (void)decode_device_id(v.payload, id);
            (void)decode_baudrate(v.payload, bps);
            break;
        }
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    // First byte: read size pattern and a small cap now and then (exercises length errors).
    FramerParams p;
    if (data[0] & 0x80) p.max_data_bytes = 64;
    const size_t step = 1 + (data[0] & 0x3F);
    const std::span<const uint8_t> in(data + 1, size - 1);
    Framer f(p);
    FrameView v;
    size_t in_frames = 0;
    for (size_t i = 0; i < in.size(); i += step) {
        f.feed(in.subspan(i, std::min(step, in.size() - i)));
        while (f.next(v)) {
            in_frames += v.frame.size();
            decode(v, p);
        }
    }
    f.finish();
    while (f.next(v)) {
        in_frames += v.frame.size();
        decode(v, p);
    }
    const auto& k = f.counters();
    check(k.bytes_in == in.size());
    check(f.pending_bytes() == 0);
    check(in_frames + k.resync_bytes + k.overflow_bytes == in.size());
    return 0;
}
