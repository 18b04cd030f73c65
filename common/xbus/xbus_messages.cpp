#include "xbus/xbus_messages.hpp"

#include "util/bytes.hpp"

namespace tumble::xbus {

namespace {

struct BaudEntry {
    uint32_t bps;
    uint8_t code;
};
// docs/protocols/xbus.md §1.1; the first entry for a rate is the one the encoder uses.
constexpr BaudEntry kBauds[] = {
    {4000000, 0x0D},
    {3686400, 0x0E},
    {2000000, 0x0C},
    {921600, 0x80},
    {921600, 0x0A},
    {460800, 0x00},
    {230400, 0x01},
    {115200, 0x02},
    {76800, 0x03},
    {57600, 0x04},
    {38400, 0x05},
    {28800, 0x06},
    {19200, 0x07},
    {14400, 0x08},
    {9600, 0x09},
    {4800, 0x0B},
};

size_t empty_frame(uint8_t m, std::span<uint8_t> out) { return encode_frame(m, {}, out); }

size_t encode_output_config(uint8_t m, const OutputConfiguration& cfg, std::span<uint8_t> out) {
    if (cfg.count > kMaxOutputConfigEntries) return 0;
    std::array<uint8_t, 4 * kMaxOutputConfigEntries> buf{};
    for (size_t i = 0; i < cfg.count; ++i) {
        store_be16(&buf[4 * i], cfg.entries[i].data_id);
        store_be16(&buf[4 * i + 2], cfg.entries[i].rate_hz);
    }
    return encode_frame(m, std::span<const uint8_t>(buf.data(), 4 * cfg.count), out);
}

}  // namespace

std::string_view message_name(uint8_t m, size_t payload_bytes) {
    switch (m) {
        case mid::kReqDid: return "ReqDID";
        case mid::kDeviceId: return "DeviceID";
        case mid::kReqConfiguration: return "ReqConfiguration";
        case mid::kConfiguration: return "Configuration";
        case mid::kRestoreFactoryDef: return "RestoreFactoryDef";
        case mid::kRestoreFactoryDefAck: return "RestoreFactoryDefAck";
        case mid::kGoToMeasurement: return "GoToMeasurement";
        case mid::kGoToMeasurementAck: return "GoToMeasurementAck";
        case mid::kReqFwRev: return "ReqFWRev";
        case mid::kFirmwareRev: return "FirmwareRev";
        case mid::kSetBaudrate: return payload_bytes ? "SetBaudrate" : "ReqBaudrate";
        case mid::kSetBaudrateAck: return payload_bytes ? "ReqBaudrateAck" : "SetBaudrateAck";
        case mid::kReqProductCode: return "ReqProductCode";
        case mid::kProductCode: return "ProductCode";
        case mid::kSetNoRotation: return "SetNoRotation";
        case mid::kSetNoRotationAck: return "SetNoRotationAck";
        case mid::kRunSelfTest: return "RunSelfTest";
        case mid::kSelfTestAck: return "SelfTestAck";
        case mid::kGoToConfig: return "GoToConfig";
        case mid::kGoToConfigAck: return "GoToConfigAck";
        case mid::kReqData: return "ReqData";
        case mid::kMtData2: return "MTData2";
        case mid::kWakeUp: return "WakeUp";
        case mid::kWakeUpAck: return "WakeUpAck";
        case mid::kReset: return "Reset";
        case mid::kResetAck: return "ResetAck";
        case mid::kError: return "Error";
        case mid::kWarning: return "Warning";
        case mid::kSetOptionFlags: return payload_bytes ? "SetOptionFlags" : "ReqOptionFlags";
        case mid::kSetOptionFlagsAck: return "SetOptionFlagsAck";
        case mid::kSetOutputConfiguration:
            return payload_bytes ? "SetOutputConfiguration" : "ReqOutputConfiguration";
        case mid::kSetOutputConfigurationAck: return "SetOutputConfigurationAck";
        default: return "Unknown";
    }
}

std::optional<uint8_t> baud_code(uint32_t bps) {
    for (const auto& b : kBauds)
        if (b.bps == bps) return b.code;
    return std::nullopt;
}

std::optional<uint32_t> baud_bps(uint8_t code) {
    for (const auto& b : kBauds)
        if (b.code == code) return b.bps;
    return std::nullopt;
}

size_t encode_go_to_config(std::span<uint8_t> out) { return empty_frame(mid::kGoToConfig, out); }
size_t encode_go_to_config_ack(std::span<uint8_t> out) {
    return empty_frame(mid::kGoToConfigAck, out);
}
size_t encode_go_to_measurement(std::span<uint8_t> out) {
    return empty_frame(mid::kGoToMeasurement, out);
}
size_t encode_go_to_measurement_ack(std::span<uint8_t> out) {
    return empty_frame(mid::kGoToMeasurementAck, out);
}
size_t encode_reset(std::span<uint8_t> out) { return empty_frame(mid::kReset, out); }
size_t encode_reset_ack(std::span<uint8_t> out) { return empty_frame(mid::kResetAck, out); }
size_t encode_wake_up(std::span<uint8_t> out) { return empty_frame(mid::kWakeUp, out); }
size_t encode_wake_up_ack(std::span<uint8_t> out) { return empty_frame(mid::kWakeUpAck, out); }
size_t encode_req_did(std::span<uint8_t> out) { return empty_frame(mid::kReqDid, out); }

size_t encode_device_id(uint64_t device_id, size_t id_bytes, std::span<uint8_t> out) {
    uint8_t buf[8];
    if (id_bytes == 4) {
        if (device_id > 0xFFFFFFFFu) return 0;
        store_be32(buf, static_cast<uint32_t>(device_id));
    } else if (id_bytes == 8) {
        store_be64(buf, device_id);
    } else {
        return 0;
    }
    return encode_frame(mid::kDeviceId, std::span<const uint8_t>(buf, id_bytes), out);
}

size_t encode_req_baudrate(std::span<uint8_t> out) { return empty_frame(mid::kSetBaudrate, out); }

size_t encode_set_baudrate(uint32_t bps, std::span<uint8_t> out) {
    const auto code = baud_code(bps);
    if (!code) return 0;
    const uint8_t c = *code;
    return encode_frame(mid::kSetBaudrate, std::span<const uint8_t>(&c, 1), out);
}

size_t encode_set_baudrate_ack(std::span<uint8_t> out) {
    return empty_frame(mid::kSetBaudrateAck, out);
}

size_t encode_req_baudrate_ack(uint32_t bps, std::span<uint8_t> out) {
    const auto code = baud_code(bps);
    if (!code) return 0;
    const uint8_t c = *code;
    return encode_frame(mid::kSetBaudrateAck, std::span<const uint8_t>(&c, 1), out);
}

size_t encode_error(uint8_t code, std::span<const uint8_t> extra, std::span<uint8_t> out) {
    std::array<uint8_t, 256> buf{};
    if (extra.size() + 1 > buf.size()) return 0;
    buf[0] = code;
    for (size_t i = 0; i < extra.size(); ++i) buf[1 + i] = extra[i];
    return encode_frame(mid::kError, std::span<const uint8_t>(buf.data(), 1 + extra.size()), out);
}

bool OutputConfiguration::add(uint16_t data_id, uint16_t rate_hz) {
    if (count >= kMaxOutputConfigEntries) return false;
    entries[count++] = {data_id, rate_hz};
    return true;
}

size_t encode_req_output_configuration(std::span<uint8_t> out) {
    return empty_frame(mid::kSetOutputConfiguration, out);
}
size_t encode_set_output_configuration(const OutputConfiguration& cfg, std::span<uint8_t> out) {
    return encode_output_config(mid::kSetOutputConfiguration, cfg, out);
}
size_t encode_set_output_configuration_ack(const OutputConfiguration& cfg, std::span<uint8_t> out) {
    return encode_output_config(mid::kSetOutputConfigurationAck, cfg, out);
}

bool decode_output_configuration(std::span<const uint8_t> payload, OutputConfiguration& cfg) {
    cfg = OutputConfiguration{};
    if (payload.size() % 4 != 0 || payload.size() / 4 > kMaxOutputConfigEntries) return false;
    for (size_t i = 0; i < payload.size(); i += 4)
        cfg.add(load_be16(&payload[i]), load_be16(&payload[i + 2]));
    return true;
}

bool decode_device_id(std::span<const uint8_t> payload, uint64_t& device_id) {
    if (payload.size() == 4)
        device_id = load_be32(payload.data());
    else if (payload.size() == 8)
        device_id = load_be64(payload.data());
    else
        return false;
    return true;
}

bool decode_baudrate(std::span<const uint8_t> payload, uint32_t& bps) {
    if (payload.size() != 1) return false;
    const auto b = baud_bps(payload[0]);
    if (!b) return false;
    bps = *b;
    return true;
}

bool decode_error(std::span<const uint8_t> payload, ErrorMessage& err) {
    if (payload.empty()) return false;
    err.code = payload[0];
    err.extra = payload.subspan(1);
    return true;
}

std::string_view error_name(uint8_t code) {
    switch (code) {
        case error_code::kPeriodOutOfRange: return "PeriodOutOfRange";
        case error_code::kInvalidMessage: return "InvalidMessage";
        case error_code::kTimerOverflow: return "TimerOverflow";
        case error_code::kBaudrateOutOfRange: return "BaudrateOutOfRange";
        case error_code::kInvalidParameter: return "InvalidParameter";
        case error_code::kDeviceError: return "DeviceError";
        default: return "Unknown";
    }
}

}  // namespace tumble::xbus
