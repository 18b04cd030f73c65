#include "config/reader.hpp"

#include <string>

#include "config/toml_impl.hpp"

namespace tumble::config {

std::string Value::kind_name() const {
    switch (kind) {
        case Kind::kString: return "a string";
        case Kind::kInt: return "an integer";
        case Kind::kFloat: return "a number";
        case Kind::kBool: return "a boolean";
        case Kind::kArray: return "an array";
    }
    return "?";
}

namespace {

int line_of(const toml::node& n) { return static_cast<int>(n.source().begin.line); }

std::optional<ParseError> to_value(const toml::node& n, const std::string& key, Value& v);

std::optional<ParseError> to_array(const toml::array& a, const std::string& key, Value& v) {
    v.kind = Value::Kind::kArray;
    for (const toml::node& e : a) {
        Value x;
        x.line = line_of(e);
        if (e.is_table())
            return ParseError{x.line, "key '" + key + "': tables in arrays are not used"};
        if (auto err = to_value(e, key, x)) return err;
        v.array.push_back(std::move(x));
    }
    return std::nullopt;
}

std::optional<ParseError> to_value(const toml::node& n, const std::string& key, Value& v) {
    if (const auto* s = n.as_string()) {
        v.kind = Value::Kind::kString;
        v.str = s->get();
    } else if (const auto* i = n.as_integer()) {
        v.kind = Value::Kind::kInt;
        v.i = i->get();
    } else if (const auto* f = n.as_floating_point()) {
        v.kind = Value::Kind::kFloat;
        v.f = f->get();
    } else if (const auto* b = n.as_boolean()) {
        v.kind = Value::Kind::kBool;
        v.b = b->get();
    } else if (const auto* a = n.as_array()) {
        return to_array(*a, key, v);
    } else {
        return ParseError{line_of(n), "key '" + key + "': dates and times are not used"};
    }
    return std::nullopt;
}

std::optional<ParseError> flatten(const toml::table& t, const std::string& prefix, Document& out) {
    for (const auto& [k, node] : t) {
        const std::string key =
            prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
        if (const auto* sub = node.as_table()) {
            out.tables[key] = line_of(node);
            if (auto err = flatten(*sub, key, out)) return err;
            continue;
        }
        Value v;
        v.line = line_of(node);
        if (auto err = to_value(node, key, v)) return err;
        out.values[key] = std::move(v);
    }
    return std::nullopt;
}

}  // namespace

std::optional<ParseError> parse(std::string_view text, Document& out) {
    toml::parse_result res = toml::parse(text, std::string_view{});
    if (!res)
        return ParseError{static_cast<int>(res.error().source().begin.line),
                          std::string(res.error().description())};
    Document doc;
    if (auto err = flatten(res.table(), "", doc)) return err;
    out = std::move(doc);
    return std::nullopt;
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
