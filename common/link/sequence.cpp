#include "link/sequence.hpp"

namespace tumble::link {

const char* seq_status_name(SeqStatus s) {
    switch (s) {
        case SeqStatus::kFirst: return "first";
        case SeqStatus::kNext: return "next";
        case SeqStatus::kGap: return "gap";
        case SeqStatus::kDuplicate: return "duplicate";
        case SeqStatus::kLate: return "late";
        case SeqStatus::kRestart: return "restart";
    }
    return "?";
}

SeqStatus SequenceTracker::observe(int64_t seq, double t_s) {
    ++received_;
    if (!started_) {
        started_ = true;
        last_ = seq;
        return SeqStatus::kFirst;
    }
    if (seq == last_ + 1) {
        last_ = seq;
        return SeqStatus::kNext;
    }
    if (seq > last_) {
        const int64_t lost = seq - last_ - 1;
        missing_ += static_cast<uint64_t>(lost);
        ++gap_count_;
        if (gaps_.size() < p_.max_gaps_kept) gaps_.push_back({t_s, last_, lost});
        last_ = seq;
        return SeqStatus::kGap;
    }
    if (seq == last_) {
        ++duplicates_;
        return SeqStatus::kDuplicate;
    }
    if (seq < p_.restart_below || last_ - seq > p_.max_late) {
        ++restarts_;
        last_ = seq;
        return SeqStatus::kRestart;
    }
    // A message counted lost has arrived after all (it does not move last_).
    ++late_;
    if (missing_ > 0) --missing_;
    return SeqStatus::kLate;
}

double SequenceTracker::missing_share() const {
    const uint64_t expected = received_ - duplicates_ + missing_;
    return expected > 0 ? static_cast<double>(missing_) / static_cast<double>(expected) : 0.0;
}

}  // namespace tumble::link
