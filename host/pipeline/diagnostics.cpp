#include "pipeline/diagnostics.hpp"

namespace tumble::pipeline {

void Diagnostics::warn(const std::string& kind, const std::string& message) {
    const uint64_t n = ++counts_[kind];
    if (!sink_) return;
    if (n <= print_per_kind_) {
        sink_("rigmap: warning [" + kind + "]: " + message);
    } else if (n == print_per_kind_ + 1) {
        sink_("rigmap: warning [" + kind +
              "]: further warnings of this kind are counted only (summary.json)");
    }
}

void Diagnostics::error(const std::string& message) {
    errors_.push_back(message);
    if (sink_) sink_("rigmap: error: " + message);
}

void Diagnostics::note(const std::string& message) {
    if (sink_) sink_("rigmap: " + message);
}

uint64_t Diagnostics::count(const std::string& kind) const {
    const auto it = counts_.find(kind);
    return it == counts_.end() ? 0 : it->second;
}

uint64_t Diagnostics::total() const {
    uint64_t t = 0;
    for (const auto& [k, n] : counts_) t += n;
    return t;
}

}  // namespace tumble::pipeline
