// TOML text written through toml++ (common/config/reader.hpp reads it back): values set by
// dotted key path, tables made on the way. No I/O: the caller writes the text.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace tumble::config {

class Writer {
  public:
    Writer();
    ~Writer();
    Writer(const Writer&) = delete;
    Writer& operator=(const Writer&) = delete;

    void set(const std::string& key, double v);
    void set(const std::string& key, int64_t v);
    void set(const std::string& key, bool v);
    void set(const std::string& key, const std::string& v);
    void set(const std::string& key, const double* v, std::size_t n);
    // Keys sorted within each table; floats in the shortest form that reads back equal.
    std::string str() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace tumble::config
