#include "rs16/constants.hpp"

namespace tumble::rs16 {

const char* return_mode_name(ReturnMode m) {
    switch (m) {
        case ReturnMode::kDual: return "dual";
        case ReturnMode::kStrongest: return "strongest";
        case ReturnMode::kLast: return "last";
    }
    return "unknown";
}

const char* decode_status_name(DecodeStatus s) {
    switch (s) {
        case DecodeStatus::kOk: return "ok";
        case DecodeStatus::kBadSize: return "bad size";
        case DecodeStatus::kBadMagic: return "bad magic";
        case DecodeStatus::kBadBlockFlag: return "bad block flag";
        case DecodeStatus::kBadAzimuth: return "bad azimuth";
        case DecodeStatus::kBadTail: return "bad tail";
    }
    return "unknown";
}

}  // namespace tumble::rs16
