// Warnings of the mapper, counted per kind and printed through a sink (the app: stderr). Every
// message names what and when (channel, event number, time; docs/rigmap.md "Bad input").
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace tumble::pipeline {

class Diagnostics {
  public:
    using Sink = std::function<void(std::string_view line)>;
    explicit Diagnostics(Sink sink = {}, uint64_t print_per_kind = 5)
        : sink_(std::move(sink)), print_per_kind_(print_per_kind) {}

    /// Counts one `kind`; prints the first print_per_kind of each kind, then a single line
    /// saying that further ones are counted only.
    void warn(const std::string& kind, const std::string& message);
    /// Always printed (errors and notes).
    void error(const std::string& message);
    void note(const std::string& message);

    const std::map<std::string, uint64_t>& counts() const { return counts_; }
    uint64_t count(const std::string& kind) const;
    uint64_t total() const;
    const std::vector<std::string>& errors() const { return errors_; }
    void set_sink(Sink sink) { sink_ = std::move(sink); }

  private:
    Sink sink_;
    uint64_t print_per_kind_;
    std::map<std::string, uint64_t> counts_;
    std::vector<std::string> errors_;
};

}  // namespace tumble::pipeline
