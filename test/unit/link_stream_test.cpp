// The receiver's judgement of a stream (docs/host.md "Loss", "Messages that are not the rig's"):
// link::SequenceTracker counts what the link lost from rigd's sequence numbers, and
// time::TimeGate tells a spike from a step by what follows a far time. Random streams with a
// fixed seed are checked against counts known by construction.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "link/sequence.hpp"
#include "time/time_gate.hpp"

namespace tumble {
namespace {

using link::SeqStatus;
using link::SequenceTracker;
using time::GateVerdict;
using time::TimeGate;

TEST(SequenceTracker, CountsEveryDroppedMessageAndWhere) {
    // 20 000 messages, each dropped with probability 2 %: the tracker's missing count is the
    // number dropped after the first received one, and every gap is placed at its seq.
    std::mt19937 rng(15);
    std::bernoulli_distribution drop(0.02);
    SequenceTracker t;
    uint64_t dropped = 0, gaps = 0;
    bool started = false, in_gap = false;
    for (int64_t seq = 0; seq < 20000; ++seq) {
        if (drop(rng)) {
            if (started) {
                ++dropped;
                if (!in_gap) ++gaps;
                in_gap = true;
            }
            continue;
        }
        const SeqStatus s = t.observe(seq, 0.01 * static_cast<double>(seq));
        EXPECT_EQ(s, !started ? SeqStatus::kFirst : in_gap ? SeqStatus::kGap : SeqStatus::kNext);
        started = true;
        in_gap = false;
    }
    EXPECT_EQ(t.missing(), dropped);
    EXPECT_EQ(t.gap_count(), gaps);
    EXPECT_NEAR(t.missing_share(),
                static_cast<double>(dropped) / static_cast<double>(t.received() + dropped),
                1e-12);
    EXPECT_GT(t.missing_share(), 0.015);
    EXPECT_LT(t.missing_share(), 0.025);
    ASSERT_EQ(t.gaps().size(), 32U);  // the first max_gaps_kept
    for (const auto& g : t.gaps())
        EXPECT_NEAR(g.t_s, 0.01 * static_cast<double>(g.after_seq + g.missing + 1), 1e-9);
}

TEST(SequenceTracker, StartsMidRunAndTellsDuplicatesLateAndRestarts) {
    SequenceTracker t;
    EXPECT_EQ(t.observe(5000, 0.0), SeqStatus::kFirst);  // a mapper started mid-run: no loss
    EXPECT_EQ(t.missing(), 0U);
    EXPECT_EQ(t.observe(5001, 0.0), SeqStatus::kNext);
    EXPECT_EQ(t.observe(5001, 0.0), SeqStatus::kDuplicate);
    EXPECT_EQ(t.observe(5004, 0.0), SeqStatus::kGap);  // 5002, 5003 lost
    EXPECT_EQ(t.missing(), 2U);
    EXPECT_EQ(t.observe(5002, 0.0), SeqStatus::kLate);  // ... 5002 was only late
    EXPECT_EQ(t.missing(), 1U);
    EXPECT_EQ(t.observe(5005, 0.0), SeqStatus::kNext);
    EXPECT_EQ(t.observe(0, 0.0), SeqStatus::kSuspect);  // rigd restarted ...
    EXPECT_EQ(t.observe(1, 0.0), SeqStatus::kRestart);  // ... as the next one confirms
    EXPECT_EQ(t.observe(3000, 0.0), SeqStatus::kGap);
    EXPECT_EQ(t.observe(100, 0.0), SeqStatus::kSuspect);  // far below: not a late message
    EXPECT_EQ(t.observe(101, 0.0), SeqStatus::kRestart);
    EXPECT_EQ(t.restarts(), 2U);
    EXPECT_EQ(t.duplicates(), 1U);
    EXPECT_EQ(t.late(), 1U);
    EXPECT_EQ(t.damaged(), 0U);
}

TEST(SequenceTracker, DamagedSeqIsASpikeNotALoss) {
    // One seq damaged far ahead, one damaged to near 0, each followed by the stream as it was:
    // counted as damaged, nothing missing, no restart. A real outage of 5000 goes on from its
    // far seq: a gap.
    SequenceTracker t;
    for (int64_t s = 0; s < 100; ++s) t.observe(s, 0.0);
    EXPECT_EQ(t.observe(92'358'976'733'196, 0.0), SeqStatus::kSuspect);
    EXPECT_EQ(t.observe(101, 0.0), SeqStatus::kNext);  // the damaged one held 100
    EXPECT_EQ(t.observe(3, 0.0), SeqStatus::kSuspect);
    EXPECT_EQ(t.observe(103, 0.0), SeqStatus::kNext);  // 3 held 102
    EXPECT_EQ(t.damaged(), 2U);
    EXPECT_EQ(t.missing(), 0U);
    EXPECT_EQ(t.restarts(), 0U);
    EXPECT_EQ(t.observe(5104, 1.0), SeqStatus::kSuspect);
    EXPECT_EQ(t.observe(5105, 1.0), SeqStatus::kGap);
    EXPECT_EQ(t.missing(), 5000U);
    EXPECT_EQ(t.damaged(), 2U);
}

// What a caller does with the verdicts: the times it uses, in order.
std::vector<double> gate_stream(TimeGate& g, const std::vector<double>& in) {
    std::vector<double> used, held;
    for (double t : in) {
        const GateVerdict v = g.judge(t);
        EXPECT_LE(g.dropped(), static_cast<int>(held.size()));
        held.erase(held.begin(), held.begin() + g.dropped());
        if (v == GateVerdict::kHold) {
            held.push_back(t);
            continue;
        }
        if (v == GateVerdict::kRelease) {
            EXPECT_EQ(g.released(), static_cast<int>(held.size()));
            used.insert(used.end(), held.begin(), held.end());
            held.clear();
        }
        used.push_back(t);
    }
    g.finish();
    return used;
}

TEST(TimeGate, ASpikeCostsItsOwnSampleAlone) {
    // 100 Hz with one sample 40 681 s ahead (a damaged t_ns): only that one goes.
    std::vector<double> in;
    for (int k = 0; k < 1000; ++k) in.push_back(7.0 + 0.01 * k);
    std::vector<double> want = in;
    in[300] += 40681.0;
    want.erase(want.begin() + 300);
    TimeGate g;
    EXPECT_EQ(gate_stream(g, in), want);
    EXPECT_EQ(g.spikes(), 1U);
    EXPECT_EQ(g.steps(), 0U);
}

TEST(TimeGate, AStepIsFollowedWithNothingLost) {
    // A 5 s outage of the link: every sample after it is used, in order, after confirm + 1.
    std::vector<double> in;
    for (int k = 0; k < 400; ++k) in.push_back(0.01 * k + (k >= 200 ? 5.0 : 0.0));
    TimeGate g;
    EXPECT_EQ(gate_stream(g, in), in);
    EXPECT_EQ(g.steps(), 1U);
    EXPECT_EQ(g.spikes(), 0U);
}

TEST(TimeGate, SpikesNextToEachOtherAndAtTheEnd) {
    std::vector<double> in, want;
    for (int k = 0; k < 100; ++k) in.push_back(0.01 * k);
    want = in;
    in[10] += 1000.0;  // two spikes far from each other and from the stream
    in[11] += 5000.0;
    in[50] += 700.0;  // two spikes that agree with each other (fewer than confirm + 1)
    in[51] += 700.0;
    in[99] += 100.0;  // the last sample: never confirmed
    for (int k : {99, 51, 50, 11, 10}) want.erase(want.begin() + k);
    TimeGate g;
    EXPECT_EQ(gate_stream(g, in), want);
    EXPECT_EQ(g.spikes(), 4U);
    EXPECT_EQ(g.unconfirmed(), 1U);
}

TEST(TimeGate, RandomSpikesInARandomStream) {
    // Against the rule stated in time_gate.hpp on 50 000 samples: isolated spikes dropped,
    // nothing else.
    std::mt19937 rng(14);
    std::uniform_real_distribution<double> dt(0.001, 0.02);
    std::bernoulli_distribution spike(0.01);
    std::vector<double> in, want;
    double t = 0.0;
    bool last_spike = false;
    for (int k = 0; k < 50000; ++k) {
        t += dt(rng);
        if (!last_spike && k > 0 && k < 49999 && spike(rng)) {
            in.push_back(t + 1e4 * (1.0 + k));
            last_spike = true;
            continue;
        }
        in.push_back(t);
        want.push_back(t);
        last_spike = false;
    }
    TimeGate g;
    EXPECT_EQ(gate_stream(g, in), want);
    EXPECT_EQ(g.spikes(), in.size() - want.size());
}

}  // namespace
}  // namespace tumble
