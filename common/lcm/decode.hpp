// One rule for taking an LCM message out of bytes (a log event, a datagram): the payload must
// be exactly the message's encoding. Shorter fails to decode; longer is not that message (LCM's
// decode returns the bytes it used and would accept a valid prefix of garbage).
#pragma once

#include <climits>
#include <cstdint>
#include <span>

namespace tumble::lcmmsg {

template <class Msg>
bool decode_exact(std::span<const uint8_t> data, Msg& m) {
    if (data.size() > static_cast<std::size_t>(INT_MAX)) return false;
    return m.decode(data.data(), 0, static_cast<int>(data.size())) == static_cast<int>(data.size());
}

}  // namespace tumble::lcmmsg
