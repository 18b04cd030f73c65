// rigdecode PROTOCOL FILE: decode a capture to one JSON object per frame (stdout) and a JSON
// summary as the last line on stderr. Exit 0: input read; 2: usage, or input that could not be
// read or is malformed (util/exit_codes.hpp).
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

#include "capture/serial_capture.hpp"
#include "cli.hpp"
#include "rigdecode.hpp"

namespace {

using tumble::Json;
using namespace tumble::rigdecode;

constexpr const char* kAbout =
    "rigdecode: decodes a capture and prints one JSON object per frame on stdout (per point\n"
    "with --points), and a JSON summary (frames, checksum_errors, resync_bytes, ...) as the\n"
    "last line on stderr.";
constexpr const char* kFileHelp =
    "a raw byte stream or a rigsim/rigreplay serial capture (TBLCAP1, with receive stamps: each\n"
    "frame then carries recv_ns)";

// One subcommand per protocol, each with its FILE; --points on rs16 only.
void add_commands(CLI::App& app, std::string& proto, std::string& path, Options& opt) {
    CLI::App* xbus = app.add_subcommand("xbus", "Xsens Xbus byte stream (MTi-30, MTi-G-710, ...)");
    CLI::App* vn100 = app.add_subcommand(
        "vn100", "VectorNav VN-100 byte stream (binary output, ASCII replies between packets)");
    CLI::App* rs16 =
        app.add_subcommand("rs16", "RoboSense RS-16 MSOP/DIFOP/UCWP datagrams in a pcap or pcapng");
    for (CLI::App* sub : {xbus, vn100}) sub->add_option("FILE", path, kFileHelp)->required();
    rs16->add_option("FILE", path, "pcap or pcapng file")->required()->type_name("FILE.pcap");
    rs16->add_flag("--points", opt.points, "one line per point instead of per packet");
    for (CLI::App* sub : {xbus, vn100, rs16})
        sub->callback([&proto, sub] { proto = sub->get_name(); });
    app.require_subcommand(1);
    app.footer("Input that cannot be decoded (unreadable, empty, malformed) exits 2.");
}

bool read_file(const std::string& path, std::vector<uint8_t>& out, std::string& err) {
    std::ifstream f(path, std::ios::binary);
    if (!f) {
        err = path + ": " + std::strerror(errno);
        return false;
    }
    out.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    if (f.bad()) {
        err = path + ": read error";
        return false;
    }
    return true;
}

// A raw stream is one chunk without stamps; a capture file is its recorded chunks.
bool split_serial(const std::vector<uint8_t>& file,
                  std::vector<SerialChunk>& chunks,
                  std::string& err) {
    if (!tumble::capture::is_capture(file)) {
        chunks.push_back({std::nullopt, file});
        return true;
    }
    tumble::capture::Reader r(file);
    tumble::capture::Chunk c;
    for (;;) {
        switch (r.next(c)) {
            case tumble::capture::ReadStatus::kOk: chunks.push_back({c.recv_ns, c.bytes}); break;
            case tumble::capture::ReadStatus::kEnd: return true;
            case tumble::capture::ReadStatus::kTruncated:
                // A capture cut short (power loss) keeps every whole record before the cut.
                std::fprintf(
                    stderr, "rigdecode: warning: capture truncated at byte %zu\n", r.offset());
                return true;
            case tumble::capture::ReadStatus::kBadLength:
                err = "bad record length at byte " + std::to_string(r.offset());
                return false;
        }
    }
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{kAbout, "rigdecode"};
    std::string proto, path;
    Options opt;
    add_commands(app, proto, path, opt);
    if (const auto rc = tumble::cli::parse(app, argc, argv)) return *rc;

    // Whatever throws below (a library's exception) is a failure of the work: exit 1, said.
    try {
        return [&]() -> int {
            std::vector<uint8_t> file;
            std::string err;
            if (!read_file(path, file, err)) {
                std::fprintf(stderr, "rigdecode: cannot read %s\n", err.c_str());
                return tumble::kUsage;
            }
            if (file.empty()) {
                std::fprintf(stderr, "rigdecode: %s: empty file\n", path.c_str());
                return tumble::kUsage;
            }

            Json summary;
            summary["protocol"] = proto;
            summary["file"] = path;
            summary["bytes"] = uint64_t{file.size()};
            int rc = 0;
            if (proto == "rs16") {
                rc = decode_rs16(file, opt, stdout, summary, err);
            } else {
                std::vector<SerialChunk> chunks;
                if (!split_serial(file, chunks, err)) {
                    std::fprintf(stderr, "rigdecode: %s: %s\n", path.c_str(), err.c_str());
                    return tumble::kUsage;
                }
                rc = proto == "xbus" ? decode_xbus(chunks, stdout, summary)
                                     : decode_vn100(chunks, stdout, summary);
            }
            if (rc != 0) {
                std::fprintf(stderr, "rigdecode: %s: %s\n", path.c_str(), err.c_str());
                return tumble::kUsage;  // a malformed file
            }
            std::fflush(stdout);
            std::fprintf(stderr, "%s\n", tumble::json_line(summary).c_str());
            return 0;
        }();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "rigdecode: %s\n", e.what());
        return tumble::kFailure;
    }
}
