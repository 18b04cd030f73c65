// A device's state on stderr when it changes (rigd -v).
#pragma once

#include <cstdio>

namespace tumble::rigd {

class StateNote {
  public:
    // `state` is a device's to_string() constant: compared by address.
    void note(const char* device, const char* state, bool verbose) {
        if (state == last_) return;
        last_ = state;
        if (verbose) std::fprintf(stderr, "rigd: %s: %s\n", device, state);
    }

  private:
    const char* last_ = nullptr;
};

}  // namespace tumble::rigd
