// toml++ as tumble uses it, for common/config's two sources only: header-only and without
// exceptions (Debian's shared build has exceptions and the firmware does not use them), floats
// printed in the shortest form that reads back equal (std::to_chars: GCC 12, and clang 14 with
// libstdc++ 12, have it).
#pragma once

#define TOML_HEADER_ONLY 1
#define TOML_EXCEPTIONS 0
#define TOML_FLOAT_CHARCONV 1
#include <toml++/toml.h>
