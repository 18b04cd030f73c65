// Placeholder until the vn100 codec lands; replaced by the codec's printer.
#include "rigdecode.hpp"
namespace tumble::rigdecode {
int decode_vn100(std::span<const SerialChunk>, std::FILE*, JsonLine& summary) {
    summary.str("error", "not implemented");
    return 1;
}
}  // namespace tumble::rigdecode
