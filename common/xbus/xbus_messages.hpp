// Xbus configuration messages and their acknowledgements (docs/protocols/xbus.md §1.1, §1.3):
// message ids, names, and encoders/decoders of the payloads the rig uses. Frames come from
// xbus_framer.hpp's encode_frame / Framer.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "xbus/xbus_framer.hpp"

namespace tumble::xbus {

namespace mid {
inline constexpr uint8_t kReqDid = 0x00;
inline constexpr uint8_t kDeviceId = 0x01;
inline constexpr uint8_t kConfiguration = 0x0D;
inline constexpr uint8_t kReqConfiguration = 0x0C;
inline constexpr uint8_t kRestoreFactoryDef = 0x0E;
inline constexpr uint8_t kRestoreFactoryDefAck = 0x0F;
inline constexpr uint8_t kGoToMeasurement = 0x10;
inline constexpr uint8_t kGoToMeasurementAck = 0x11;
inline constexpr uint8_t kReqFwRev = 0x12;
inline constexpr uint8_t kFirmwareRev = 0x13;
inline constexpr uint8_t kSetBaudrate = 0x18;  // LEN 0: ReqBaudrate
inline constexpr uint8_t kSetBaudrateAck = 0x19;
inline constexpr uint8_t kReqProductCode = 0x1C;
inline constexpr uint8_t kProductCode = 0x1D;
inline constexpr uint8_t kSetNoRotation = 0x22;
inline constexpr uint8_t kSetNoRotationAck = 0x23;
inline constexpr uint8_t kRunSelfTest = 0x24;
inline constexpr uint8_t kSelfTestAck = 0x25;
inline constexpr uint8_t kGoToConfig = 0x30;
inline constexpr uint8_t kGoToConfigAck = 0x31;
inline constexpr uint8_t kReqData = 0x34;
inline constexpr uint8_t kMtData2 = 0x36;
inline constexpr uint8_t kWakeUp = 0x3E;
inline constexpr uint8_t kWakeUpAck = 0x3F;
inline constexpr uint8_t kReset = 0x40;
inline constexpr uint8_t kResetAck = 0x41;
inline constexpr uint8_t kError = 0x42;
inline constexpr uint8_t kWarning = 0x43;
inline constexpr uint8_t kSetOptionFlags = 0x48;
inline constexpr uint8_t kSetOptionFlagsAck = 0x49;
inline constexpr uint8_t kSetOutputConfiguration = 0xC0;  // LEN 0: ReqOutputConfiguration
inline constexpr uint8_t kSetOutputConfigurationAck = 0xC1;
}  // namespace mid

// The message's name; Set and Req share a MID and differ by payload length (docs/protocols/xbus.md
// §1.2), e.g. 0x18 with LEN 0 is "ReqBaudrate", with one byte "SetBaudrate". "Unknown" otherwise.
std::string_view message_name(uint8_t mid, size_t payload_bytes);

// Baud codes, docs/protocols/xbus.md §1.1 Table 7. 921600 encodes as 0x80 (what the verified frames
// use); both 0x80 and 0x0A decode to it.
std::optional<uint8_t> baud_code(uint32_t bps);
std::optional<uint32_t> baud_bps(uint8_t code);

// --- encoders: each writes one whole frame into `out`, returns its size or 0 when `out` is
// too small (or the argument cannot be encoded).
size_t encode_go_to_config(std::span<uint8_t> out);
size_t encode_go_to_config_ack(std::span<uint8_t> out);
size_t encode_go_to_measurement(std::span<uint8_t> out);
size_t encode_go_to_measurement_ack(std::span<uint8_t> out);
size_t encode_reset(std::span<uint8_t> out);
size_t encode_reset_ack(std::span<uint8_t> out);
size_t encode_wake_up(std::span<uint8_t> out);
size_t encode_wake_up_ack(std::span<uint8_t> out);
size_t encode_req_did(std::span<uint8_t> out);
// 4 bytes on the 10/100-series, 8 on the 600-series (docs/protocols/xbus.md §1.3).
size_t encode_device_id(uint64_t device_id, size_t id_bytes, std::span<uint8_t> out);
size_t encode_req_baudrate(std::span<uint8_t> out);
size_t encode_set_baudrate(uint32_t bps, std::span<uint8_t> out);
size_t encode_set_baudrate_ack(std::span<uint8_t> out);
// The answer to ReqBaudrate: SetBaudrateAck carrying the current code.
size_t encode_req_baudrate_ack(uint32_t bps, std::span<uint8_t> out);
size_t encode_error(uint8_t code, std::span<const uint8_t> extra, std::span<uint8_t> out);

// --- output configuration: N × (u16 data id, u16 rate), N ≤ 32 (docs/protocols/xbus.md §1.3).
inline constexpr size_t kMaxOutputConfigEntries = 32;
inline constexpr uint16_t kRateMax = 0xFFFF;  // "send with every message"; 0 means it too
struct OutputConfigEntry {
    uint16_t data_id = 0;
    uint16_t rate_hz = 0;
    friend bool operator==(const OutputConfigEntry&, const OutputConfigEntry&) = default;
};
struct OutputConfiguration {
    std::array<OutputConfigEntry, kMaxOutputConfigEntries> entries{};
    size_t count = 0;
    std::span<const OutputConfigEntry> view() const { return {entries.data(), count}; }
    bool add(uint16_t data_id, uint16_t rate_hz);  // false when full
};
size_t encode_req_output_configuration(std::span<uint8_t> out);
size_t encode_set_output_configuration(const OutputConfiguration& cfg, std::span<uint8_t> out);
// The ack lists the configuration the device applied.
size_t encode_set_output_configuration_ack(const OutputConfiguration& cfg, std::span<uint8_t> out);

// --- decoders of payloads (a FrameView's payload). They return false on a size that does
// not fit the message.
bool decode_output_configuration(std::span<const uint8_t> payload, OutputConfiguration& cfg);
bool decode_device_id(std::span<const uint8_t> payload, uint64_t& device_id);
// SetBaudrate / SetBaudrateAck with one code byte; false for an unknown code too.
bool decode_baudrate(std::span<const uint8_t> payload, uint32_t& bps);

// Error (0x42): one code byte, maybe more (docs/protocols/xbus.md §1.3).
namespace error_code {
inline constexpr uint8_t kPeriodOutOfRange = 3;
inline constexpr uint8_t kInvalidMessage = 4;
inline constexpr uint8_t kTimerOverflow = 30;
inline constexpr uint8_t kBaudrateOutOfRange = 32;
inline constexpr uint8_t kInvalidParameter = 33;
inline constexpr uint8_t kDeviceError = 40;
}  // namespace error_code
struct ErrorMessage {
    uint8_t code = 0;
    std::span<const uint8_t> extra;
};
bool decode_error(std::span<const uint8_t> payload, ErrorMessage& err);
std::string_view error_name(uint8_t code);

}  // namespace tumble::xbus
