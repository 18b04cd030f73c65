// Placeholder until the RS-16 codec lands; replaced by the codec's printer.
#include "rigdecode.hpp"
namespace tumble::rigdecode {
int decode_rs16(std::span<const uint8_t>, const Options&, std::FILE*, JsonLine&,
                std::string& error) {
    error = "not implemented";
    return 1;
}
}  // namespace tumble::rigdecode
