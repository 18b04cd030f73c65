// rigdecode PROTOCOL FILE: decode a capture to one JSON object per frame (stdout) and a JSON
// summary as the last line on stderr. Exit 0: input read; 1: could not be read; 2: usage.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

#include "capture/serial_capture.hpp"
#include "rigdecode.hpp"

namespace {

using tumble::JsonLine;
using namespace tumble::rigdecode;

constexpr const char* kUsage =
    "usage: rigdecode xbus FILE\n"
    "       rigdecode vn100 FILE\n"
    "       rigdecode rs16 FILE.pcap [--points]\n"
    "\n"
    "Decodes a capture and prints one JSON object per frame on stdout (per point with\n"
    "--points), and a JSON summary (frames, checksum_errors, resync_bytes, ...) as the last\n"
    "line on stderr.\n"
    "  xbus   Xsens Xbus byte stream (MTi-30, MTi-G-710, ...)\n"
    "  vn100  VectorNav VN-100 byte stream (binary output, ASCII replies between packets)\n"
    "  rs16   RoboSense RS-16 MSOP/DIFOP/UCWP datagrams in a pcap or pcapng file\n"
    "FILE is a raw byte stream or a rigsim/rigreplay serial capture (TBLCAP1, with receive\n"
    "stamps: each frame then carries recv_ns).\n"
    "Exit status: 0 input read (whatever it held), 1 input could not be read, 2 usage error.\n";

int usage_error(const std::string& what) {
    std::fprintf(stderr, "rigdecode: %s\n%s", what.c_str(), kUsage);
    return 2;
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
            case tumble::capture::ReadStatus::kOk:
                chunks.push_back({c.recv_ns, c.bytes});
                break;
            case tumble::capture::ReadStatus::kEnd:
                return true;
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
    std::vector<std::string_view> args(argv + 1, argv + argc);
    Options opt;
    std::vector<std::string_view> pos;
    for (auto a : args) {
        if (a == "-h" || a == "--help") {
            std::fputs(kUsage, stdout);
            return 0;
        }
        if (a == "--points")
            opt.points = true;
        else if (a.starts_with("--"))
            return usage_error("unknown option " + std::string(a));
        else
            pos.push_back(a);
    }
    if (pos.size() != 2) return usage_error("expected PROTOCOL and FILE");
    const std::string proto(pos[0]), path(pos[1]);
    if (proto != "xbus" && proto != "vn100" && proto != "rs16")
        return usage_error("unknown protocol '" + proto + "' (xbus, vn100 or rs16)");
    if (opt.points && proto != "rs16") return usage_error("--points applies to rs16 only");

    std::vector<uint8_t> file;
    std::string err;
    if (!read_file(path, file, err)) {
        std::fprintf(stderr, "rigdecode: cannot read %s\n", err.c_str());
        return 1;
    }
    if (file.empty()) {
        std::fprintf(stderr, "rigdecode: %s: empty file\n", path.c_str());
        return 1;
    }

    JsonLine summary;
    summary.str("protocol", proto).str("file", path).num("bytes", uint64_t{file.size()});
    int rc = 0;
    if (proto == "rs16") {
        rc = decode_rs16(file, opt, stdout, summary, err);
    } else {
        std::vector<SerialChunk> chunks;
        if (!split_serial(file, chunks, err)) {
            std::fprintf(stderr, "rigdecode: %s: %s\n", path.c_str(), err.c_str());
            return 1;
        }
        rc = proto == "xbus" ? decode_xbus(chunks, stdout, summary)
                             : decode_vn100(chunks, stdout, summary);
    }
    if (rc != 0) {
        std::fprintf(stderr, "rigdecode: %s: %s\n", path.c_str(), err.c_str());
        return rc;
    }
    std::fflush(stdout);
    std::fprintf(stderr, "%s\n", summary.finish().c_str());
    return 0;
}
