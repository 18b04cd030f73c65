// What a receiver can tell of the link from rigd's sequence numbers (docs/host.md "Loss"):
// rigd numbers every message of a stream from 0 (rig.lidar_packet_t.seq per UDP port,
// rig.imu_sample_t.seq per device, docs/lcm.md), so a receiver that sees seq jump from n to
// n + k + 1 lost k messages between rigd and itself (LCM over UDP, a recording lcm-logger
// made). rigd's own losses (datagrams that never reached rigd) are not in seq: they are
// rig.lidar_packet_t.missing_before. No I/O.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace tumble::link {

enum class SeqStatus : uint8_t {
    kFirst,      // the first message seen (a receiver started mid-run counts nothing before it)
    kNext,       // seq = previous + 1
    kGap,        // seq > previous + 1: the messages between were lost
    kDuplicate,  // seq = previous
    kLate,       // a little below the previous: reordered, one message counted lost arrived
    kRestart,    // far below the previous, or near 0: rigd restarted its count
    kSuspect,    // far from the previous either way: the next message says restart, gap or
                 // a damaged seq (the message itself is whole as far as this says)
};

const char* seq_status_name(SeqStatus s);

struct SequenceParams {
    // A seq below this after a higher one is a new rigd (its count restarts at 0).
    int64_t restart_below = 16;
    // A seq at most this far below the previous is a late (reordered) message; further is a
    // restart. LCM over one link reorders by a few messages at most.
    int64_t max_late = 256;
    // A jump forward of more than this (or a restart) is a suspect until the next message: one
    // that goes on from it confirms it, one that goes on from before it makes it a damaged
    // seq (a spike: counted, no loss). 4096 is 5 s of MSOP at 750/s.
    int64_t max_jump = 4096;
    // Gaps remembered with their time (the rest are counted only).
    std::size_t max_gaps_kept = 32;
};

struct SeqGap {
    double t_s = 0.0;       // time of the message after the gap [s]
    int64_t after_seq = 0;  // the last seq before the gap
    int64_t missing = 0;    // messages lost in it
};

class SequenceTracker {
  public:
    explicit SequenceTracker(SequenceParams p = {}) : p_(p) {}
    /// One received message of the stream, with its seq and its time (for the gap list).
    SeqStatus observe(int64_t seq, double t_s);

    uint64_t received() const { return received_; }
    uint64_t missing() const { return missing_; }
    uint64_t duplicates() const { return duplicates_; }
    uint64_t late() const { return late_; }
    uint64_t restarts() const { return restarts_; }
    /// Messages whose seq was a spike (the stream went on from before it).
    uint64_t damaged() const { return damaged_; }
    uint64_t gap_count() const { return gap_count_; }
    /// The first max_gaps_kept gaps.
    const std::vector<SeqGap>& gaps() const { return gaps_; }
    /// missing / (messages that should have arrived), 0 before anything arrived.
    double missing_share() const;

  private:
    bool far(int64_t seq) const;
    SeqStatus step(int64_t seq, double t_s);
    SequenceParams p_;
    bool started_ = false;
    int64_t last_ = 0;
    bool suspect_ = false;
    int64_t suspect_seq_ = 0;
    double suspect_t_s_ = 0.0;
    uint64_t received_ = 0, missing_ = 0, duplicates_ = 0, late_ = 0, restarts_ = 0;
    uint64_t damaged_ = 0;
    uint64_t gap_count_ = 0;
    std::vector<SeqGap> gaps_;
};

}  // namespace tumble::link
