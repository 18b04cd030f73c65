#include "config/toml_lite.hpp"

#include <cctype>
#include <charconv>
#include <cmath>

namespace tumble::config {

std::string Value::kind_name() const {
    switch (kind) {
        case Kind::kString:
            return "a string";
        case Kind::kInt:
            return "an integer";
        case Kind::kFloat:
            return "a number";
        case Kind::kBool:
            return "a boolean";
        case Kind::kArray:
            return "an array";
    }
    return "?";
}

namespace {

class Parser {
  public:
    Parser(std::string_view text, Document& doc) : s_(text), doc_(doc) {}

    std::optional<ParseError> run() {
        while (pos_ < s_.size()) {
            skip_blank();
            if (pos_ >= s_.size()) break;
            const char c = s_[pos_];
            if (c == '\n') {
                next_line();
                continue;
            }
            if (c == '#') {
                skip_comment();
                continue;
            }
            if (c == '[') {
                if (!table_header()) return err_;
            } else if (!key_value()) {
                return err_;
            }
        }
        return std::nullopt;
    }

  private:
    bool fail(const std::string& m) {
        err_ = ParseError{line_, m};
        return false;
    }
    void next_line() {
        ++pos_;
        ++line_;
    }
    void skip_blank() {
        while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\r'))
            ++pos_;
    }
    void skip_comment() {
        while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
    }
    // After a value or header: only blanks and a comment may follow on the line.
    bool end_of_line() {
        skip_blank();
        if (pos_ < s_.size() && s_[pos_] == '#') skip_comment();
        if (pos_ < s_.size() && s_[pos_] != '\n') return fail("unexpected text after the value");
        return true;
    }
    static bool bare(char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
    }
    bool key_path(std::string& out) {
        out.clear();
        for (;;) {
            skip_blank();
            const size_t b = pos_;
            while (pos_ < s_.size() && bare(s_[pos_])) ++pos_;
            if (pos_ == b) return fail("expected a key");
            out.append(s_.substr(b, pos_ - b));
            skip_blank();
            if (pos_ < s_.size() && s_[pos_] == '.') {
                out.push_back('.');
                ++pos_;
                continue;
            }
            return true;
        }
    }
    bool table_header() {
        ++pos_;
        if (pos_ < s_.size() && s_[pos_] == '[')
            return fail("arrays of tables ([[...]]) are not supported");
        std::string path;
        if (!key_path(path)) return false;
        if (pos_ >= s_.size() || s_[pos_] != ']') return fail("expected ']' after the table name");
        ++pos_;
        if (doc_.tables.count(path)) return fail("table [" + path + "] defined twice");
        doc_.tables[path] = line_;
        table_ = path;
        return end_of_line();
    }
    bool key_value() {
        std::string key;
        if (!key_path(key)) return false;
        if (pos_ >= s_.size() || s_[pos_] != '=')
            return fail("expected '=' after key '" + key + "'");
        ++pos_;
        const std::string full = table_.empty() ? key : table_ + "." + key;
        Value v;
        v.line = line_;
        if (!value(v, full)) return false;
        if (doc_.values.count(full)) return fail("key '" + full + "' defined twice");
        doc_.values[full] = std::move(v);
        return end_of_line();
    }
    bool value(Value& v, const std::string& key) {
        skip_blank();
        if (pos_ >= s_.size() || s_[pos_] == '\n')
            return fail("missing value for key '" + key + "'");
        const char c = s_[pos_];
        if (c == '"') return string_value(v);
        if (c == '[') return array_value(v, key);
        if (s_.substr(pos_, 4) == "true") {
            v.kind = Value::Kind::kBool;
            v.b = true;
            pos_ += 4;
            return true;
        }
        if (s_.substr(pos_, 5) == "false") {
            v.kind = Value::Kind::kBool;
            v.b = false;
            pos_ += 5;
            return true;
        }
        return number_value(v, key);
    }
    bool string_value(Value& v) {
        ++pos_;
        v.kind = Value::Kind::kString;
        while (pos_ < s_.size() && s_[pos_] != '"') {
            char c = s_[pos_];
            if (c == '\n') return fail("unterminated string");
            if (c == '\\') {
                if (++pos_ >= s_.size()) return fail("unterminated string");
                switch (s_[pos_]) {
                    case 'n':
                        c = '\n';
                        break;
                    case 't':
                        c = '\t';
                        break;
                    case '"':
                        c = '"';
                        break;
                    case '\\':
                        c = '\\';
                        break;
                    default:
                        return fail("unknown escape in string");
                }
            }
            v.str.push_back(c);
            ++pos_;
        }
        if (pos_ >= s_.size()) return fail("unterminated string");
        ++pos_;
        return true;
    }
    bool number_value(Value& v, const std::string& key) {
        const size_t b = pos_;
        while (pos_ < s_.size() && (bare(s_[pos_]) || s_[pos_] == '.' || s_[pos_] == '+')) ++pos_;
        std::string tok;
        for (char c : s_.substr(b, pos_ - b))
            if (c != '_') tok.push_back(c);
        if (tok.empty()) return fail("bad value for key '" + key + "'");
        const char* first = tok.data();
        const char* last = tok.data() + tok.size();
        if (*first == '+') ++first;
        const bool is_float =
            tok.find_first_of(".eE") != std::string::npos && tok.rfind("0x", 0) != 0;
        if (!is_float) {
            int base = 10;
            std::string_view body(first, static_cast<size_t>(last - first));
            if (body.starts_with("0x")) {
                base = 16;
                first += 2;
            }
            auto r = std::from_chars(first, last, v.i, base);
            if (r.ec == std::errc() && r.ptr == last) {
                v.kind = Value::Kind::kInt;
                return true;
            }
        } else {
            auto r = std::from_chars(first, last, v.f);
            if (r.ec == std::errc() && r.ptr == last && std::isfinite(v.f)) {
                v.kind = Value::Kind::kFloat;
                return true;
            }
        }
        return fail("bad value '" + tok + "' for key '" + key + "' (strings need quotes)");
    }
    bool array_value(Value& v, const std::string& key) {
        ++pos_;
        v.kind = Value::Kind::kArray;
        const int open_line = line_;
        auto unterminated = [&] {
            line_ = open_line;  // name the line where the array began
            return fail("unterminated array for key '" + key + "'");
        };
        for (;;) {
            skip_space_and_comments();
            if (pos_ >= s_.size()) return unterminated();
            if (s_[pos_] == ']') {
                ++pos_;
                return true;
            }
            Value e;
            e.line = line_;
            if (!value(e, key)) return false;
            if (e.kind == Value::Kind::kArray) return fail("nested arrays are not supported");
            v.array.push_back(std::move(e));
            skip_space_and_comments();
            if (pos_ >= s_.size()) return unterminated();
            if (s_[pos_] == ',') {
                ++pos_;
                continue;
            }
            if (pos_ < s_.size() && s_[pos_] == ']') {
                ++pos_;
                return true;
            }
            return fail("expected ',' or ']' in the array of key '" + key + "'");
        }
    }
    void skip_space_and_comments() {
        for (;;) {
            skip_blank();
            if (pos_ < s_.size() && s_[pos_] == '#') skip_comment();
            if (pos_ < s_.size() && s_[pos_] == '\n') {
                next_line();
                continue;
            }
            return;
        }
    }

    std::string_view s_;
    Document& doc_;
    size_t pos_ = 0;
    int line_ = 1;
    std::string table_;
    ParseError err_;
};

}  // namespace

std::optional<ParseError> parse(std::string_view text, Document& out) {
    return Parser(text, out).run();
}

const Value* Reader::find(const std::string& key) {
    auto it = doc_.values.find(key);
    if (it == doc_.values.end()) return nullptr;
    used_[key] = true;
    return &it->second;
}

void Reader::error(const std::string& key, const std::string& what) {
    auto it = doc_.values.find(key);
    const int line = it == doc_.values.end() ? 0 : it->second.line;
    errors_.push_back(file_ + ":" + std::to_string(line) + ": key '" + key + "': " + what);
}

bool Reader::has(const std::string& key) const { return doc_.values.count(key) != 0; }

bool Reader::has_table(const std::string& table) const {
    if (doc_.tables.count(table)) return true;
    const std::string prefix = table + ".";
    for (const auto& [k, v] : doc_.values)
        if (k.rfind(prefix, 0) == 0) return true;
    return false;
}

void Reader::accept_table(const std::string& table) {
    const std::string prefix = table + ".";
    for (const auto& [k, v] : doc_.values)
        if (k.rfind(prefix, 0) == 0) used_[k] = true;
}

bool Reader::get(const std::string& key, double& out, double min, double max) {
    const Value* v = find(key);
    if (!v) return false;
    if (!v->is_number()) {
        error(key, "expected a number, got " + v->kind_name());
        return false;
    }
    const double x = v->as_double();
    if (x < min || x > max) {
        error(key,
              "value " + std::to_string(x) + " out of range [" + std::to_string(min) + ", " +
                  std::to_string(max) + "]");
        return false;
    }
    out = x;
    return true;
}

bool Reader::get(const std::string& key, int64_t& out, int64_t min, int64_t max) {
    const Value* v = find(key);
    if (!v) return false;
    if (v->kind != Value::Kind::kInt) {
        error(key, "expected an integer, got " + v->kind_name());
        return false;
    }
    if (v->i < min || v->i > max) {
        error(key,
              "value " + std::to_string(v->i) + " out of range [" + std::to_string(min) + ", " +
                  std::to_string(max) + "]");
        return false;
    }
    out = v->i;
    return true;
}

bool Reader::get(const std::string& key, int& out, int min, int max) {
    int64_t x = out;
    if (!get(key, x, min, max)) return false;
    out = static_cast<int>(x);
    return true;
}

bool Reader::get(const std::string& key, bool& out) {
    const Value* v = find(key);
    if (!v) return false;
    if (v->kind != Value::Kind::kBool) {
        error(key, "expected true or false, got " + v->kind_name());
        return false;
    }
    out = v->b;
    return true;
}

bool Reader::get(const std::string& key, std::string& out) {
    const Value* v = find(key);
    if (!v) return false;
    if (v->kind != Value::Kind::kString) {
        error(key, "expected a string, got " + v->kind_name());
        return false;
    }
    out = v->str;
    return true;
}

bool Reader::get_one_of(const std::string& key,
                        std::string& out,
                        const std::vector<std::string>& allowed) {
    std::string s;
    if (!get(key, s)) return false;
    for (const auto& a : allowed)
        if (a == s) {
            out = s;
            return true;
        }
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    error(key, "'" + s + "' is not one of: " + list);
    return false;
}

bool Reader::get_vec(const std::string& key, double* out, size_t n) {
    const Value* v = find(key);
    if (!v) return false;
    if (v->kind != Value::Kind::kArray || v->array.size() != n) {
        error(key, "expected an array of " + std::to_string(n) + " numbers");
        return false;
    }
    for (const auto& e : v->array)
        if (!e.is_number()) {
            error(key, "expected an array of " + std::to_string(n) + " numbers");
            return false;
        }
    for (size_t i = 0; i < n; ++i) out[i] = v->array[i].as_double();
    return true;
}

void Reader::check_unknown() {
    for (const auto& [k, v] : doc_.values)
        if (!used_.count(k))
            errors_.push_back(file_ + ":" + std::to_string(v.line) + ": unknown key '" + k + "'");
}

}  // namespace tumble::config
