// The exit-code rule of every tumble program (issue 9): one meaning per code, so scripts and
// tests treat all programs alike. No I/O here; tools/cli/cli.hpp maps command-line parse
// errors onto it and prints the rule at the end of every --help.
#pragma once

namespace tumble {

enum ExitCode : int {
    kOk = 0,       // the work was done (also after --help, on a requested stop, and when the
                   // input was damaged or lost in part: the run is degraded, its summary says
                   // what and where; a script that needs a whole run reads `degraded`)
    kFailure = 1,  // the work could not be done: an output not writable, a device, socket
                   // or LCM that cannot be opened, an unexpected error while running
    kUsage = 2,    // usage or bad input: a bad option or argument, a bad configuration, an
                   // input that cannot be read or holds nothing to work on
};

// The last line of every --help (the Python tools print the same sentence).
inline constexpr const char* kExitStatusLine =
    "Exit status: 0 ok (a degraded run too), 1 failure, 2 usage or bad input.";

}  // namespace tumble
