// A strict subset of TOML for configuration files (rigd, rigmap, rigsaave): tables
// `[a.b]`, `key = value` with bare or dotted keys, strings, integers, floats, booleans and
// arrays of those (one line or several). Parsing works on text (no I/O); every value keeps
// its line so that errors name the file, the line and the key.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tumble::config {

struct Value {
    enum class Kind { kString, kInt, kFloat, kBool, kArray };
    Kind kind = Kind::kInt;
    std::string str;
    int64_t i = 0;
    double f = 0.0;
    bool b = false;
    std::vector<Value> array;
    int line = 0;

    bool is_number() const { return kind == Kind::kInt || kind == Kind::kFloat; }
    double as_double() const { return kind == Kind::kInt ? static_cast<double>(i) : f; }
    std::string kind_name() const;
};

struct ParseError {
    int line = 0;
    std::string message;
};

// Key path ("rs16.msop_port") -> value. Table headers also appear, as kArray-free markers,
// in `tables` so that an empty table is still known.
struct Document {
    std::map<std::string, Value> values;
    std::map<std::string, int> tables;  // table path -> line
};

// Parses `text` into `out`. Returns the first error, if any.
std::optional<ParseError> parse(std::string_view text, Document& out);

// Typed access that collects every problem as one line naming the file, line and key, and
// reports keys nobody asked for (typos) as unknown.
class Reader {
  public:
    Reader(const Document& doc, std::string file) : doc_(doc), file_(std::move(file)) {}

    // Each get leaves `out` unchanged when the key is absent (the struct's default stays).
    // Returns true when the key was present and valid.
    bool get(const std::string& key, double& out, double min, double max);
    bool get(const std::string& key, int64_t& out, int64_t min, int64_t max);
    bool get(const std::string& key, int& out, int min, int max);
    bool get(const std::string& key, bool& out);
    bool get(const std::string& key, std::string& out);
    bool get_one_of(const std::string& key,
                    std::string& out,
                    const std::vector<std::string>& allowed);
    bool get_vec(const std::string& key, double* out, size_t n);
    bool has(const std::string& key) const;
    bool has_table(const std::string& table) const;
    // Marks every key under `table` as known (a section handled elsewhere).
    void accept_table(const std::string& table);

    void error(const std::string& key, const std::string& what);
    // Adds an error for each key never read; call after every get.
    void check_unknown();
    const std::vector<std::string>& errors() const { return errors_; }
    const std::string& file() const { return file_; }

  private:
    const Value* find(const std::string& key);
    const Document& doc_;
    std::string file_;
    std::map<std::string, bool> used_;
    std::vector<std::string> errors_;
};

}  // namespace tumble::config
