// UCWP, the host's configuration write (docs/protocols/rs16.md §4.2). Built from a decoded DIFOP so
// the network, FOV and phase bytes go back exactly as the unit reported them: a zero-filled ETH
// block would change the lidar's address.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "rs16/constants.hpp"
#include "rs16/difop.hpp"
#include "rs16/ymd_time.hpp"

namespace tumble::rs16 {

namespace ucwp_offset {
inline constexpr size_t kMotSpd = 8;
inline constexpr size_t kEth = 10;
inline constexpr size_t kFov = 32;
inline constexpr size_t kTime = 36;
inline constexpr size_t kMotPhase = 46;
}  // namespace ucwp_offset

struct Ucwp {
    uint16_t rpm = 600;
    std::array<uint8_t, kEthBytes> eth_raw{};
    uint16_t fov_start_cdeg = 0;
    uint16_t fov_end_cdeg = 36000;
    std::optional<YmdTime> time;  // absent: the ten bytes are zero (keep the unit's clock)
    uint16_t motor_phase_deg = 0;
};

// §2.3: the only rates the motor accepts; any other value stops it.
inline constexpr bool is_legal_rpm(uint16_t rpm) { return rpm == 300 || rpm == 600 || rpm == 1200; }

// nullopt when rpm is not 300/600/1200 or the time is outside 2000..2255.
std::optional<Ucwp> ucwp_from_difop(const Difop& d,
                                    uint16_t rpm,
                                    std::optional<int64_t> utc_ns = std::nullopt);

// Bytes 48..1247 are zero: the sources do not specify them (§4.2).
void encode_ucwp(const Ucwp& u, std::span<uint8_t, kPacketBytes> out);
DecodeStatus decode_ucwp(std::span<const uint8_t> bytes, Ucwp& out);

}  // namespace tumble::rs16
