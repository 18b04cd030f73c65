// Capture files on byte buffers (no I/O): classic pcap read and write (both byte orders, µs
// and ns magics) and pcapng read (SHB, IDB, EPB, SPB, obsolete PB; other blocks skipped).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pcap/net.hpp"

namespace tumble::pcap {

enum class Format : uint8_t { kUnknown, kClassic, kPcapng };

// A record longer than this is a corrupt length, not a packet (pcap's own cap is 256 KiB).
inline constexpr uint32_t kMaxCaplen = 262144;
inline constexpr size_t kMaxInterfaces = 64;

struct Packet {
    int64_t ts_ns = 0;   // capture time, ns since 1970 (pcapng: after if_tsoffset)
    bool has_ts = true;  // false for a pcapng Simple Packet Block
    uint32_t link_type = kLinkEthernet;
    uint32_t interface_id = 0;
    uint32_t orig_len = 0;
    std::span<const uint8_t> data;  // the captured bytes (may be shorter than orig_len)
    size_t offset = 0;              // byte offset of the record / block in the file
};

enum class ReadStatus : uint8_t {
    kOk,
    kEnd,        // clean end of file
    kTruncated,  // the last record runs past the end: a warning, the records before are good
    kError,      // malformed: error() names what and the byte offset
};

class Reader {
  public:
    // Reads the file header. False (with error()) when the file is neither format.
    bool open(std::span<const uint8_t> file);
    ReadStatus next(Packet& out);
    Format format() const { return format_; }
    const std::string& error() const { return error_; }
    size_t offset() const { return pos_; }
    uint64_t skipped_blocks() const { return skipped_blocks_; }

  private:
    struct Interface {
        uint32_t link_type = kLinkEthernet;
        uint32_t snaplen = 0;
        uint64_t units_per_s = 1000000;  // if_tsresol, default µs
        int64_t offset_s = 0;            // if_tsoffset
    };

    ReadStatus next_classic(Packet& out);
    ReadStatus next_pcapng(Packet& out);
    ReadStatus fail(const std::string& what, size_t at);
    bool read_shb(size_t at, size_t block_len);
    bool read_idb(size_t at, std::span<const uint8_t> body);
    uint16_t u16(const uint8_t* p) const;
    uint32_t u32(const uint8_t* p) const;

    std::span<const uint8_t> file_;
    size_t pos_ = 0;
    Format format_ = Format::kUnknown;
    bool big_endian_ = false;  // byte order of the current file / section
    std::string error_;
    // classic
    bool nanos_ = false;
    uint32_t link_type_ = kLinkEthernet;
    // pcapng, per section
    std::array<Interface, kMaxInterfaces> ifaces_{};
    size_t n_ifaces_ = 0;
    uint64_t skipped_blocks_ = 0;
};

// Detects the format from the first four bytes.
Format detect(std::span<const uint8_t> file);

enum class TimeResolution : uint8_t { kMicro, kNano };

// Classic pcap, little-endian, version 2.4.
class Writer {
  public:
    explicit Writer(TimeResolution res = TimeResolution::kMicro,
                    uint32_t link_type = kLinkEthernet,
                    uint32_t snaplen = 65535);
    // One record; bytes beyond snaplen are cut (orig_len keeps the full length).
    void append(int64_t ts_ns, std::span<const uint8_t> frame);
    // Ethernet/IPv4/UDP around `payload` (link type must be Ethernet).
    void append_udp(int64_t ts_ns, const UdpFrameSpec& spec, std::span<const uint8_t> payload);
    const std::vector<uint8_t>& bytes() const { return buf_; }

  private:
    TimeResolution res_;
    uint32_t snaplen_;
    std::vector<uint8_t> buf_;
    std::vector<uint8_t> frame_;
};

}  // namespace tumble::pcap
