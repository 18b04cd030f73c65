#include "config/writer.hpp"

#include <sstream>

#include "config/toml_impl.hpp"

namespace tumble::config {

struct Writer::Impl {
    toml::table root;

    // The table that holds the last part of `key`, made on the way.
    std::pair<toml::table*, std::string> parent(const std::string& key) {
        toml::table* t = &root;
        std::size_t begin = 0;
        for (std::size_t dot = key.find('.'); dot != std::string::npos;
             dot = key.find('.', begin)) {
            const std::string part = key.substr(begin, dot - begin);
            auto [it, inserted] = t->insert(part, toml::table{});
            t = it->second.as_table();
            begin = dot + 1;
        }
        return {t, key.substr(begin)};
    }
    template <typename T>
    void put(const std::string& key, T&& v) {
        auto [t, last] = parent(key);
        t->insert_or_assign(last, std::forward<T>(v));
    }
};

Writer::Writer() : impl_(std::make_unique<Impl>()) {}
Writer::~Writer() = default;

void Writer::set(const std::string& key, double v) { impl_->put(key, v); }
void Writer::set(const std::string& key, int64_t v) { impl_->put(key, v); }
void Writer::set(const std::string& key, bool v) { impl_->put(key, v); }
void Writer::set(const std::string& key, const std::string& v) { impl_->put(key, v); }
void Writer::set(const std::string& key, const double* v, std::size_t n) {
    toml::array a;
    for (std::size_t i = 0; i < n; ++i) a.push_back(v[i]);
    impl_->put(key, std::move(a));
}

std::string Writer::str() const {
    std::ostringstream s;
    s << toml::toml_formatter(impl_->root, toml::format_flags::none);
    s << '\n';
    return s.str();
}

}  // namespace tumble::config
