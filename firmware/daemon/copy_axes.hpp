// Per-axis values from a device's or SAAVE's arrays into an LCM message's fixed arrays.
#pragma once

#include <cstddef>

namespace tumble::rigd {

template <typename Dst, std::size_t N, typename Src>
void copy_axes(Dst (&dst)[N], const Src& src) {
    for (std::size_t i = 0; i < N; ++i) dst[i] = static_cast<Dst>(src[i]);
}

}  // namespace tumble::rigd
