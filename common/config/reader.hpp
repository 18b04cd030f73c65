// Configuration files (rigd, rigmap, rigsaave, the rig file) as TOML, parsed by toml++ into a
// flat document: every value under its dotted key path ("rig.mti30.p_rig_m") with the line it
// stands on, so that every problem is one `file:line: key` line. Parsing works on text (no I/O).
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

// Key path ("rs16.msop_port") -> value; `tables` has every table path with its line, so that
// an empty table is still known.
struct Document {
    std::map<std::string, Value> values;
    std::map<std::string, int> tables;
};

// Parses `text` (any TOML 1.0) into `out`. Returns the error, if any. TOML values that no
// configuration of tumble uses (dates, times, arrays of tables) are errors naming their line.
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

    void error(const std::string& key, const std::string& what);
    // Adds an error for each key never read; call after every get.
    void check_unknown();
    const std::vector<std::string>& errors() const { return errors_; }
    const std::string& file() const { return file_; }
    const Document& document() const { return doc_; }

  private:
    const Value* find(const std::string& key);
    const Document& doc_;
    std::string file_;
    std::map<std::string, bool> used_;
    std::vector<std::string> errors_;
};

}  // namespace tumble::config
