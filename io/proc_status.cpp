#include "io/proc_status.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace tumble::io {

long proc_status_kib(const char* key) {
    std::FILE* f = std::fopen("/proc/self/status", "r");
    if (f == nullptr) return -1;
    const std::size_t n = std::strlen(key);
    char line[256];
    long kib = -1;
    while (std::fgets(line, sizeof line, f)) {
        if (std::strncmp(line, key, n) == 0 && line[n] == ':') {
            kib = std::strtol(line + n + 1, nullptr, 10);
            break;
        }
    }
    std::fclose(f);
    return kib;
}

}  // namespace tumble::io
