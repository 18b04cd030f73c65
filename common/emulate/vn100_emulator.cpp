#include "emulate/vn100_emulator.hpp"

#include <cstring>
#include <string>

namespace tumble::emulate {

using namespace vn100;

Vn100Emulator::Vn100Emulator(const Vn100EmulatorParams& p) : SerialEmulator(p) {}

void Vn100Emulator::send_sentence(std::string_view body) {
    const Command c = make_command(body, ChecksumMode::kXor8);
    out_.push(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(c.buf.data()), c.len));
}

void Vn100Emulator::send_error(int code) {
    ++counters_.errors_sent;
    send_sentence("VNERR," + std::string(code < 10 ? "0" : "") + std::to_string(code));
}

void Vn100Emulator::on_host_bytes(std::span<const uint8_t> bytes) {
    tumble::feed_all(host_framer_, bytes, [&](const Frame& f) { handle(f); });
}

void Vn100Emulator::handle(const Frame& f) {
    if (f.kind != FrameKind::kAscii || !p_.answer_config) {
        ++counters_.ignored;
        return;
    }
    ++counters_.commands;
    if (!f.sentence.checksum_ok) return send_error(3);  // invalid checksum
    Reply r;
    if (!parse_reply(f.sentence.body, r) || r.talker != "VN") return send_error(4);
    const std::string echo(f.sentence.body);
    if (r.command == "ASY") {
        if (r.n_params != 1 || (r.params[0] != "0" && r.params[0] != "1")) return send_error(7);
        async_on_ = r.params[0] == "1";
        return send_sentence(echo);
    }
    if (r.command == "WRG") {
        if (r.reg == p_.refuse_register) return send_error(7);  // invalid parameter
        switch (r.reg) {
            case kRegBaudRate: {
                uint32_t baud = 0;
                constexpr uint32_t ok[] = {
                    9600, 19200, 38400, 57600, 115200, 128000, 230400, 460800, 921600};
                if (r.n_params < 1 || !parse_u32(r.params[0], 10, baud) ||
                    std::find(std::begin(ok), std::end(ok), baud) == std::end(ok))
                    return send_error(7);
                send_sentence(echo);
                out_.switch_baud_after_queued(
                    baud);  // the reply leaves at the old rate (docs/protocols/vn100.md §2.1)
                return;
            }
            case kRegAdor:
            case kRegAdof:
                if (r.n_params < 1) return send_error(5);
                return send_sentence(echo);
            case kRegBinaryOutput1: {
                int output = 0;
                BinaryOutputConfig cfg;
                if (!parse_binary_output(r, output, cfg) || !is_vn100(cfg.sel) ||
                    (cfg.async_mode != 0 && cfg.rate_divisor == 0))
                    return send_error(7);
                bin_ = cfg;
                configured_by_host_ = true;
                phase_ = 0.0;
                return send_sentence(echo);
            }
            default: return send_error(8);  // invalid register
        }
    }
    if (r.command == "RRG") {
        if (r.reg != kRegBinaryOutput1) return send_error(8);
        // The device answers with the register's contents in the write's format.
        const Command w = write_binary_output(1, bin_, ChecksumMode::kXor8);
        std::string body(w.str().substr(1, w.len - 1));  // drop '$'
        body = body.substr(0, body.find('*'));
        body.replace(0, 5, "VNRRG");
        return send_sentence(body);
    }
    send_error(4);  // invalid command
}

namespace {

// The IMU group's AngularRate and Accel carry the same compensated values as the Common
// group's (docs/protocols/vn100.md §2.3; rigd's to_sample takes either): a recording with one
// group answers a host that configured the other, instead of sending zeros.
void fill_equivalent_fields(const Packet& in, Packet& out) {
    const auto copy3 = [](float* dst, const float* src) {
        std::memcpy(dst, src, 3 * sizeof(float));
    };
    const bool imu_rate = in.sel.has(kImu, imu::kAngularRate);
    const bool common_rate = in.sel.has(kCommon, common::kAngularRate);
    if (!imu_rate && common_rate) copy3(out.imu.angular_rate_radps, in.common.angular_rate_radps);
    if (imu_rate && !common_rate) copy3(out.common.angular_rate_radps, in.imu.angular_rate_radps);
    const bool imu_accel = in.sel.has(kImu, imu::kAccel);
    const bool common_accel = in.sel.has(kCommon, common::kAccel);
    if (!imu_accel && common_accel) copy3(out.imu.accel_mps2, in.common.accel_mps2);
    if (imu_accel && !common_accel) copy3(out.common.accel_mps2, in.imu.accel_mps2);
}

}  // namespace

bool Vn100Emulator::on_recorded_packet(std::span<const uint8_t> packet, int64_t now_ns) {
    if (!have_t0_) {
        t0_ns_ = now_ns;
        have_t0_ = true;
    }
    if (!async_on_) return false;
    if (!configured_by_host_) {
        out_.push(packet);
        ++counters_.sent_packets;
        return true;
    }
    if (bin_.async_mode == 0 || bin_.rate_divisor == 0) return false;
    phase_ += (800.0 / bin_.rate_divisor) / p_.source_rate_hz;
    if (phase_ < 1.0 - 1e-9) {
        ++counters_.decimated;
        return false;
    }
    phase_ -= 1.0;
    if (decode_packet(packet, in_) != DecodeStatus::kOk) return false;
    outp_ = in_;
    outp_.sel = bin_.sel;
    fill_equivalent_fields(in_, outp_);
    if (!in_.sel.has(0, common::kTimeStartup))
        outp_.common.time_startup_ns = static_cast<uint64_t>(now_ns - t0_ns_) + 1'000'000'000u;
    const size_t n = encode_packet(outp_, tx_);
    if (n == 0) return false;
    out_.push(std::span<const uint8_t>(tx_).first(n));
    ++counters_.sent_packets;
    return true;
}

size_t Vn100Emulator::on_recorded_bytes(std::span<const uint8_t> bytes, int64_t now_ns) {
    if (!have_t0_) {
        t0_ns_ = now_ns;
        have_t0_ = true;
    }
    return relay_recorded(
        bytes,
        async_on_,
        counters_.sent_packets,
        [](const Frame& f) { return f.kind == FrameKind::kBinary; },
        [&](const Frame& f) { return on_recorded_packet(f.bytes, now_ns); });
}

}  // namespace tumble::emulate
