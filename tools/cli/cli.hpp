// Command lines of all tumble programs (rigd, rigmap, rigmap_bench, rigdecode, rigsim,
// rigreplay, rigsaave, rigeval_saave, rigeval_scans): CLI11 with one exit-code rule
// (util/exit_codes.hpp). This is the edge, not the core: it prints, so it lives outside
// common/ and links as the header-only target tumble_cli.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "util/exit_codes.hpp"

namespace tumble::cli {

// The rule as the last line of the help of `app` and of each of its subcommands.
inline void add_exit_status_footer(CLI::App& app) {
    const std::string footer = app.get_footer();
    app.footer(footer.empty() ? kExitStatusLine : footer + "\n" + kExitStatusLine);
    for (CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
        add_exit_status_footer(*sub);
}

// Checks of a number option with a short message (CLI11's own ranges print the whole range of
// a double). The conversion itself stays CLI11's (a bad number is its error).
inline CLI::Validator at_least(double min, bool inclusive) {
    const std::string bound = (inclusive ? ">= " : "> ") + CLI::detail::to_string(min);
    return CLI::Validator(
        [=](std::string& text) -> std::string {
            double v = 0.0;
            if (!CLI::detail::lexical_cast(text, v)) return "not a number: " + text;
            return (inclusive ? v >= min : v > min) ? "" : "must be " + bound + ", not " + text;
        },
        "");
}
inline CLI::Validator non_negative() { return at_least(0.0, true); }
inline CLI::Validator positive() { return at_least(0.0, false); }

// One line on stderr, "PROG: what (see PROG --help)", for a usage error found after parsing
// (a rule CLI11 does not express); returns kUsage.
inline int usage_error(const CLI::App& app, const std::string& what) {
    const std::string& prog = app.get_name();
    std::fprintf(stderr, "%s: %s (see %s --help)\n", prog.c_str(), what.c_str(), prog.c_str());
    return kUsage;
}

// One line on stderr, "PROG: what", for an error found while working; returns `code`.
inline int fail(const std::string& prog, int code, const std::string& what) {
    std::fprintf(stderr, "%s: %s\n", prog.c_str(), what.c_str());
    return code;
}

// The program's work after parsing: an exception out of it is a failure of the work (kFailure,
// said on stderr), not an abort.
template <typename Work>
int run_guarded(const CLI::App& app, Work&& work) {
    try {
        return work();
    } catch (const std::exception& e) {
        return fail(app.get_name(), kFailure, e.what());
    }
}

// Parses the command line. nullopt: go on. Otherwise the program returns the value: kOk after
// --help (printed on stdout, the selected subcommand's), kUsage after a parse error (CLI11's
// message, one line on stderr) instead of CLI11's own codes (100 and up).
inline std::optional<int> parse(CLI::App& app, int argc, const char* const* argv) {
    add_exit_status_footer(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
        std::fputs(app.help().c_str(), stdout);
        return kOk;
    } catch (const CLI::CallForAllHelp&) {
        std::fputs(app.help("", CLI::AppFormatMode::All).c_str(), stdout);
        return kOk;
    } catch (const CLI::ParseError& e) {
        return usage_error(app, e.what());
    }
    return std::nullopt;
}

}  // namespace tumble::cli
