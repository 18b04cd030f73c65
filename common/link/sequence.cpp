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
        case SeqStatus::kSuspect: return "suspect";
    }
    return "?";
}

bool SequenceTracker::far(int64_t seq) const {
    if (seq > last_) return seq - last_ > p_.max_jump;
    return seq < last_ && (seq < p_.restart_below || last_ - seq > p_.max_late);
}

SeqStatus SequenceTracker::observe(int64_t seq, double t_s) {
    ++received_;
    if (!started_) {
        started_ = true;
        last_ = seq;
        return SeqStatus::kFirst;
    }
    if (suspect_) {
        suspect_ = false;
        // Going on from the suspect and not from before it: it was real (a long outage, rigd
        // restarted).
        if (far(seq) && seq > suspect_seq_ && seq - suspect_seq_ <= p_.max_jump) {
            const SeqStatus then = step(suspect_seq_, suspect_t_s_);
            const SeqStatus now = step(seq, t_s);
            return now == SeqStatus::kNext ? then : now;
        }
        // Going on from before it: its seq was damaged. It held the next slot.
        ++damaged_;
        if (seq > last_ + 1) ++last_;
    }
    if (far(seq)) {
        suspect_ = true;
        suspect_seq_ = seq;
        suspect_t_s_ = t_s;
        return SeqStatus::kSuspect;
    }
    return step(seq, t_s);
}

SeqStatus SequenceTracker::step(int64_t seq, double t_s) {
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
