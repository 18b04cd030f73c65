#include "pipeline/mapper.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

#include "icp/cpu_time.hpp"
#include "lcm/channels.hpp"
#include "lcm/decode.hpp"
#include "lcm/imu_integrity.hpp"
#include "lcm/schema.hpp"
#include "rig/calibration_t.hpp"
#include "rig/imu_sample_t.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rig/rig_file.hpp"
#include "rig/rig_lcm.hpp"
#include "rs16/difop.hpp"
#include "rs16/msop.hpp"

namespace tumble::pipeline {

namespace {

using icp::thread_cpu_s;

std::string fmt_s(double t_s) {
    char b[48];
    std::snprintf(b, sizeof b, "%.6f s", t_s);
    return b;
}

template <class Msg>
bool decode(std::span<const uint8_t> data, Msg& m) {
    return lcmmsg::decode_exact(data, m);
}

}  // namespace

Mapper::Mapper(const MapperConfig& cfg, const RigOverrides& rig_overrides, Diagnostics& diag)
    : cfg_(cfg),
      overrides_(rig_overrides),
      diag_(diag),
      ch_msop_(cfg.channel_prefix + channels::kRs16Msop),
      ch_difop_(cfg.channel_prefix + channels::kRs16Difop),
      ch_imu_(cfg.channel_prefix +
              (cfg.imu == "vn100" ? channels::kImuVn100 : channels::kImuMti30)),
      ch_calib_(cfg.channel_prefix + channels::kCalibration),
      assembler_(cfg.scans),
      imu_(cfg.imu_buffer),
      map_(cfg.map),
      imu_gate_{time::TimeGate(cfg.time_gate), {}, "IMU"},
      msop_gate_{time::TimeGate(cfg.time_gate), {}, "MSOP"} {
    for (const std::string* ch : {&ch_msop_, &ch_difop_, &ch_imu_})
        links_.push_back(LinkStream{*ch, link::SequenceTracker{}});
    if (!cfg_.bind_rig.empty()) bound_ = rigspec::RigIdentity{cfg_.bind_rig, {}};
    imu_gate_.held.reserve(static_cast<std::size_t>(cfg_.time_gate.confirm) + 1);
    msop_gate_.held.reserve(static_cast<std::size_t>(cfg_.time_gate.confirm) + 1);
}

Mapper::~Mapper() = default;

std::string Mapper::where(std::string_view channel, int64_t event, double t_s) const {
    std::string s = "channel " + std::string(channel) + " event " + std::to_string(event);
    if (t_s != 0.0) s += " t=" + fmt_s(t_s);
    return s;
}

void Mapper::see_time(double t_s) {
    if (!have_time_) {
        totals_.first_data_s = totals_.last_data_s = t_s;
        have_time_ = true;
    }
    totals_.first_data_s = std::min(totals_.first_data_s, t_s);
    totals_.last_data_s = std::max(totals_.last_data_s, t_s);
}

void Mapper::on_event(std::string_view channel,
                      std::span<const uint8_t> data,
                      int64_t event_num,
                      int64_t log_time_us) {
    ++totals_.events;
    const std::string at = where(channel, event_num, static_cast<double>(log_time_us) * 1e-6);
    if (channel == ch_msop_) {
        on_msop(data, event_num, at);
    } else if (channel == ch_imu_) {
        on_imu(data, event_num, at);
    } else if (channel == ch_difop_) {
        on_difop(data, at);
    } else if (channel == ch_calib_) {
        on_calibration(data, at);
    } else {
        ++totals_.other;
        return;
    }
    settle_rig(false);
    pump(false);
}

void Mapper::on_calibration(std::span<const uint8_t> data, const std::string& at) {
    ++totals_.calibration;
    rig::calibration_t m{};
    const int schema = lcmmsg::decode_calibration(data, m);
    if (schema == 0) {
        diag_.warn("decode",
                   at + ": cannot decode rig.calibration_t (" + std::to_string(data.size()) +
                       " bytes): ignored");
        return;
    }
    rigspec::Rig r;
    const std::vector<std::string> problems = rigspec::from_message(m, r);
    if (!bound_to(r, at)) return;
    // The first one describes the run; rigd repeats it every second.
    if (rig_ready_) return;
    for (const auto& p : problems) diag_.warn("calibration", at + ": " + p);
    bound_ = rigspec::RigIdentity::of(r);
    totals_.rig_identity = bound_->describe();
    rig_ = r;
    totals_.rig_from_message = true;
    totals_.calibration_schema = schema;
    totals_.rig_source = "calibration message";
    configure_from_rig();
}

// Whether a calibration is the bound rig's (docs/host.md "Messages that are not the rig's"):
// the one named by [mapper] rig / --rig, else the first calibration taken. Another rig's is
// counted and never applied.
bool Mapper::bound_to(const rigspec::Rig& r, const std::string& at) {
    const rigspec::RigIdentity id = rigspec::RigIdentity::of(r);
    if (!bound_ || bound_->admits(id)) return true;
    ++totals_.calibration_foreign;
    diag_.warn("foreign-calibration",
               at + ": a calibration of " + id.describe() + ", not of the rig bound to (" +
                   bound_->describe() + "): ignored");
    return false;
}

// rigd numbers each stream's messages (link/sequence.hpp): a jump is what the link lost.
void Mapper::see_seq(LinkStream& l, int64_t seq, double t_s, const std::string& at) {
    const uint64_t before = l.seq.missing();
    switch (l.seq.observe(seq, t_s)) {
        case link::SeqStatus::kGap:
            if (&l == &links_[0])
                msop_link_lost_ += static_cast<uint32_t>(l.seq.missing() - before);
            diag_.warn("link-gap",
                       at + ": " + std::to_string(l.seq.missing() - before) +
                           " messages missing before this one by rigd's seq (seq " +
                           std::to_string(seq) + ")");
            break;
        case link::SeqStatus::kRestart:
            diag_.warn("link-restart",
                       at + ": seq " + std::to_string(seq) + ": rigd's count restarted");
            break;
        case link::SeqStatus::kDuplicate:
            diag_.warn("link-duplicate", at + ": seq " + std::to_string(seq) + " again");
            break;
        default: break;
    }
}

void Mapper::settle_rig(bool final_call) {
    if (rig_ready_) return;
    const bool waited = have_time_ && totals_.last_data_s - totals_.first_data_s > cfg_.rig_wait_s;
    if (!waited && !final_call) return;
    diag_.warn("missing-channel",
               "no " + ch_calib_ + " message in the first " + fmt_s(cfg_.rig_wait_s) +
                   " of data: the default rig" +
                   (overrides_.any() ? " with the config file's values" : "") +
                   " is used (docs/rig.md)");
    rig_ = rigspec::default_rig();
    totals_.rig_source = "default";
    configure_from_rig();
}

void Mapper::configure_from_rig() {
    if (overrides_.any()) {
        overrides_.apply(rig_);
        totals_.rig_source += " + config";
    }
    for (const auto& p : rig_.validate()) diag_.warn("calibration", "rig: " + p);
    const auto T_l_i = rig_.T_lidar_sensor(cfg_.imu);
    if (!T_l_i) {
        diag_.warn("calibration",
                   "rig has no pose for 'rs16' or '" + cfg_.imu +
                       "': the IMU is taken at the lidar (identity extrinsic)");
    }
    T_imu_lidar_ = T_l_i ? T_l_i->inverse() : Eigen::Isometry3d::Identity();
    // Filters: the cage box of the calibration (lidar frame).
    cfg_.filters.cage = filters::Box{rig_.cage_min_lidar_m, rig_.cage_max_lidar_m};
    if (rig_.lidar_range_resolution_m > 0.0)
        assembler_.set_range_resolution(rig_.lidar_range_resolution_m);
    if (!assembler_.set_beam_calibration(rig_.beam_elevation_deg, rig_.beam_range_offset_m))
        diag_.warn("calibration", "rig: a beam table has neither 0 nor 16 entries: not used");
    // IMU noise and SAAVE from the rig's IMU calibration.
    ImuBufferParams ip = cfg_.imu_buffer;
    ip.saave = cfg_.saave && cfg_.imu == "mti30";
    if (cfg_.saave && cfg_.imu != "mti30")
        diag_.warn("config", "SAAVE runs on the MTi-30 only: off");
    const rigspec::ImuCalib* ic = rig_.imu(cfg_.imu);
    const rigspec::ImuCalib calib = ic ? *ic : rigspec::ImuCalib{};
    ip.rate_hz = calib.rate_hz > 0.0 ? calib.rate_hz : 100.0;
    ip.gyro_psd_rad2ps = calib.gyro_noise_density * calib.gyro_noise_density;
    for (int i = 0; i < 9; ++i) {
        ip.gyro_correction[static_cast<std::size_t>(i)] = calib.gyro_correction(i / 3, i % 3);
        ip.accel_correction[static_cast<std::size_t>(i)] = calib.accel_correction(i / 3, i % 3);
    }
    // SAAVE's parameters from the rig (rigspec::saave_params_from_rig, as rigd and rigsaave),
    // then the config's [saave] keys over them.
    ip.saave_params = rigspec::saave_params_from_rig(rig_, ip.saave_params);
    overrides_.apply_saave(ip.saave_params);
    imu_.set_params(ip);
    RegistrationParams rp = cfg_.reg;
    rp.T_imu_lidar = T_imu_lidar_;
    rp.stretcher.prior.noise.gyro_psd_rad2ps = ip.gyro_psd_rad2ps;
    rp.stretcher.prior.noise.accel_psd_m2ps3 =
        calib.accel_noise_density * calib.accel_noise_density;
    reg_ = cfg_.method == Method::kIcp ? make_icp_registration(rp) : make_stretch_registration(rp);
    rig_ready_ = true;
}

void Mapper::on_difop(std::span<const uint8_t> data, const std::string& at) {
    ++totals_.difop;
    rig::lidar_packet_t m{};
    rs16::Difop d;
    if (lcmmsg::decode_lidar_packet(data, m) == 0 ||
        rs16::decode_difop(std::span<const uint8_t>(m.data.data(), m.data.size()), d) !=
            rs16::DecodeStatus::kOk) {
        diag_.warn("bad-packet", at + ": not a valid DIFOP: ignored");
        return;
    }
    see_seq(links_[1], m.seq, static_cast<double>(m.recv_ns) * 1e-9, at);
    if (!assembler_.has_difop()) {
        assembler_.set_difop(d);
        if (rig_ready_ && rig_.lidar_range_resolution_m > 0.0)
            assembler_.set_range_resolution(rig_.lidar_range_resolution_m);
        flush_msop();
    }
}

void Mapper::flush_msop() {
    msop_flushed_ = true;
    for (PendingMsop& p : msop_wait_) feed_msop({p.data, p.t_ns, p.recv_ns, p.judged}, p.event);
    msop_wait_.clear();
    msop_wait_.shrink_to_fit();
}

// One message through its stream's time gate (time/time_gate.hpp): what the gate found to be a
// spike is warned and dropped, a far time is held, a step releases the held messages in order;
// `use` takes each message that goes on.
template <class Held, class Use>
void Mapper::through_gate(GatedStream<Held>& g, double t_s, Held now, Use use) {
    const time::GateVerdict v = g.gate.judge(t_s);
    for (int i = 0; i < g.gate.dropped(); ++i) {
        diag_.warn("far-time",
                   g.held[static_cast<std::size_t>(i)].at + ": " + g.name +
                       " time far from the stream's and not followed: dropped");
        ++totals_.far_time_dropped;
    }
    if (g.gate.dropped() > 0) g.held.clear();
    if (v == time::GateVerdict::kHold) {
        g.held.push_back(std::move(now));
        return;
    }
    if (v == time::GateVerdict::kRelease) {
        ++totals_.far_time_steps;
        diag_.note(g.held.front().at + ": the " + g.name +
                   " stream's time stepped: followed from here");
        for (Held& h : g.held) use(h);
        g.held.clear();
    }
    use(now);
}

// Far times the end of input left unconfirmed are dropped: nothing followed them.
template <class Held>
void Mapper::end_gate(GatedStream<Held>& g) {
    for (const Held& h : g.held)
        diag_.warn("far-time",
                   h.at + ": " + g.name + " time far from the stream's at the end: dropped");
    totals_.far_time_dropped += static_cast<uint64_t>(g.gate.finish());
    g.held.clear();
}

// The sequence numbers count what the link lost; the gate keeps a packet whose time is far
// from the stream's aside until what follows says spike or step (time/time_gate.hpp).
void Mapper::on_msop(std::span<const uint8_t> data, int64_t event, const std::string& at) {
    ++totals_.msop;
    rig::lidar_packet_t m{};
    if (lcmmsg::decode_lidar_packet(data, m) == 0) {
        diag_.warn("decode",
                   at + ": cannot decode rig.lidar_packet_t (" + std::to_string(data.size()) +
                       " bytes): packet dropped");
        return;
    }
    // A datagram that is no MSOP (wrong size, bad header: another sender's, or damaged) is
    // refused before its seq and time are believed (docs/host.md "Messages that are not the
    // rig's").
    rs16::YmdTime header_time;
    if (const rs16::DecodeStatus ds =
            rs16::check_msop(std::span<const uint8_t>(m.data.data(), m.data.size()), header_time);
        ds != rs16::DecodeStatus::kOk) {
        diag_.warn("bad-packet",
                   at + ": MSOP refused (" + rs16::decode_status_name(ds) + "): dropped");
        return;
    }
    const double t_s = static_cast<double>(m.t_ns != 0 ? m.t_ns : m.recv_ns) * 1e-9;
    see_seq(links_[0], m.seq, t_s, at);
    through_gate(msop_gate_, t_s, HeldMsop{std::move(m), event, at}, [this](HeldMsop& h) {
        accept_msop(h.m, h.event, h.at);
    });
}

void Mapper::accept_msop(rig::lidar_packet_t& m, int64_t event, const std::string& at) {
    if (!msop_flushed_) {
        const double t = static_cast<double>(m.recv_ns) * 1e-9;
        if (msop_wait_.empty()) first_msop_s_ = t;
        msop_wait_.push_back(
            {std::move(m.data), m.t_ns, m.recv_ns, event, lcmmsg::judged_continuity(m)});
        if (t - first_msop_s_ > cfg_.difop_wait_s) {
            diag_.warn("missing-channel",
                       at + ": no " + ch_difop_ + " in the first " + fmt_s(cfg_.difop_wait_s) +
                           " of lidar data: nominal vertical angles");
            flush_msop();
        }
        return;
    }
    feed_msop({m.data, m.t_ns, m.recv_ns, lcmmsg::judged_continuity(m)}, event);
}

void Mapper::feed_msop(const MsopIn& packet, int64_t event) {
    bool completed = false;
    rs16::DecodeStatus ds = rs16::DecodeStatus::kOk;
    // The link's losses go with the next packet the assembler takes (the delay of the DIFOP
    // wait and the time gate moves them by a few packets at most).
    MsopIn in = packet;
    in.link_missing_before = std::exchange(msop_link_lost_, 0);
    const PacketStatus st = assembler_.add(in, done_, completed, &ds);
    if (st != PacketStatus::kOk) msop_link_lost_ += in.link_missing_before;
    const double t_s = static_cast<double>(in.t_ns != 0 ? in.t_ns : in.recv_ns) * 1e-9;
    if (st == PacketStatus::kDecodeError) {
        diag_.warn("bad-packet",
                   where(ch_msop_, event, t_s) + ": MSOP refused (" + rs16::decode_status_name(ds) +
                       "): dropped");
        return;
    }
    if (st == PacketStatus::kTimeBackwards) {
        diag_.warn("time-backwards",
                   where(ch_msop_, event, t_s) +
                       ": packet time earlier than the previous packet's: dropped");
        return;
    }
    see_time(t_s);
    if (!completed) return;
    ++totals_.scans_assembled;
    if (done_.missing_packets > 0) {
        diag_.warn("lidar-gap",
                   where(ch_msop_, event, t_s) + ": scan " + std::to_string(done_.index) +
                       " misses " + std::to_string(done_.missing_packets) + " packets");
    }
    if (pending_.size() >= cfg_.max_pending_scans) {
        const RawScan& old = pending_.front();
        diag_.warn("imu-coverage",
                   "scan " + std::to_string(old.index) +
                       " at t=" + fmt_s(static_cast<double>(old.t_first_ns) * 1e-9) +
                       " dropped: no IMU data covers it");
        ++totals_.scans_dropped;
        pending_.pop_front();
    }
    pending_.push_back(std::move(done_));
    done_ = RawScan{};
}

void Mapper::on_imu(std::span<const uint8_t> data, int64_t event, const std::string& at) {
    ++totals_.imu;
    rig::imu_sample_t m{};
    if (!decode(data, m)) {
        diag_.warn("decode",
                   at + ": cannot decode rig.imu_sample_t (" + std::to_string(data.size()) +
                       " bytes): sample dropped");
        return;
    }
    RawImu s;
    s.t_s =
        static_cast<double>(imu_sample_time_ns(m.t_ns, m.recv_ns, m.raw_len, cfg_.imu_baud_bps)) *
        1e-9;
    const std::string here = where(ch_imu_, event, s.t_s);
    // The seq says what the transport lost; the frame says whether what came is whole.
    see_seq(links_[2], m.seq, s.t_s, here);
    // A message whose fields its own device frame does not bear out was damaged after rigd.
    if (const lcmmsg::RawVerdict rv = lcmmsg::check_imu_raw(m);
        rv == lcmmsg::RawVerdict::kBadFrame || rv == lcmmsg::RawVerdict::kMismatch) {
        ++totals_.imu_damaged;
        diag_.warn("imu-integrity",
                   at + ": " + std::string(lcmmsg::to_string(rv)) + " (" +
                       std::to_string(m.raw.size()) + " raw bytes): sample dropped");
        return;
    } else if (rv == lcmmsg::RawVerdict::kUnchecked) {
        ++totals_.imu_unchecked;
    }
    for (int k = 0; k < 3; ++k) {
        s.gyro_radps[k] = m.gyro_radps[k];
        s.accel_mps2[k] = m.accel_mps2[k];
        s.gyro_clip[static_cast<std::size_t>(k)] = m.gyro_clip[k];
        s.accel_clip[static_cast<std::size_t>(k)] = m.accel_clip[k];
    }
    through_gate(imu_gate_, s.t_s, HeldImu{s, here}, [this](HeldImu& h) { accept_imu(h.s, h.at); });
}

void Mapper::accept_imu(const RawImu& s, const std::string& here) {
    double gap_s = 0.0;
    switch (imu_.push(s, &gap_s)) {
        case ImuStatus::kNonFinite:
            diag_.warn("non-finite", here + ": NaN or infinite IMU value: sample dropped");
            return;
        case ImuStatus::kTimeBackwards:
            diag_.warn("time-backwards",
                       here + ": IMU time not after the previous sample's (" +
                           fmt_s(imu_.last_time_s()) + "): sample dropped");
            return;
        case ImuStatus::kGap:
            diag_.warn("imu-gap",
                       here + ": " + fmt_s(gap_s) +
                           " without IMU samples before this one: the last sample is held over it");
            break;
        case ImuStatus::kOk: break;
    }
    see_time(s.t_s);
}

void Mapper::pump(bool final_call) {
    if (!rig_ready_) return;
    if (!imu_.init()) {
        if (!imu_.try_init(final_call)) return;
        const StaticInit& si = *imu_.init();
        totals_.static_init = si;
        char b[256];
        std::snprintf(b,
                      sizeof b,
                      "static start %.3f..%.3f s (%zu samples): gyro bias [%.5f %.5f %.5f] rad/s, "
                      "|g| %.4f m/s^2",
                      si.t_begin_s,
                      si.t_end_s,
                      si.samples,
                      si.gyro_bias_radps.x(),
                      si.gyro_bias_radps.y(),
                      si.gyro_bias_radps.z(),
                      si.mean_accel_imu_mps2.norm());
        if (!si.found_static) {
            diag_.warn("no-static-start",
                       std::string("the run does not start static (") + fmt_s(si.t_begin_s) +
                           "): gravity and gyro bias are rough guesses");
        }
        diag_.note(b);
    }
    while (!pending_.empty()) {
        RawScan& s = pending_.front();
        const double t_end = static_cast<double>(s.t_last_ns) * 1e-9;
        if (!imu_.covers(t_end)) {
            if (!final_call) return;
            if (imu_.empty() || imu_.last_time_s() < t_end - 2.0 / imu_.params().rate_hz) {
                diag_.warn("imu-coverage",
                           "scan " + std::to_string(s.index) + " (" + fmt_s(t_end) +
                               ") after the last IMU sample: dropped");
                ++totals_.scans_dropped;
                pending_.pop_front();
                continue;
            }
        }
        process(s);
        pending_.pop_front();
    }
}

bool Mapper::initial_state(const RawScan& scan, imu::NavState& x) {
    const StaticInit& si = *imu_.init();
    const double t0 = static_cast<double>(scan.t_first_ns) * 1e-9;
    if (t0 < imu_.first_time_s()) {
        diag_.warn("imu-coverage",
                   "scan " + std::to_string(scan.index) + " (" + fmt_s(t0) +
                       ") before the first IMU sample: dropped");
        return false;
    }
    imu::NavState s0;
    s0.t_s = si.t_begin_s;
    s0.q_w_b = si.q_w_imu();
    // From the static interval to the scan (a scan before the interval: the rig was at rest
    // there too, or the guess is as good as any).
    if (t0 > s0.t_s) imu_.samples_for(si.t_begin_s, t0, samples_);
    x = t0 > s0.t_s
            ? imu::propagate(
                  s0, samples_, t0, si.g_w_mps2(), imu::Biases{}, cfg_.reg.stretcher.prior.noise)
            : s0;
    x.t_s = t0;
    // Map frame (docs/lcm.md): gravity-aligned, the lidar's yaw and position at the first scan.
    const Eigen::Matrix3d R_w_l = (x.q_w_b * T_imu_lidar_.linear()).matrix();
    const double yaw = std::atan2(R_w_l(1, 0), R_w_l(0, 0));
    const Eigen::Quaterniond q_yaw(Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()));
    x.q_w_b = (q_yaw * x.q_w_b).normalized();
    x.v_w_mps = q_yaw * x.v_w_mps;
    x.p_w_m = -(x.q_w_b * T_imu_lidar_.translation());
    return true;
}

void Mapper::to_lidar_states(const RegistrationOutput& out,
                             std::span<const imu::ImuSample> samples,
                             std::vector<LidarState>& states) const {
    const Eigen::Quaterniond q_b_l(T_imu_lidar_.linear());
    const Eigen::Vector3d p_b_l = T_imu_lidar_.translation();
    const Eigen::Matrix3d R_l_b = q_b_l.conjugate().toRotationMatrix();
    const double gyro_var = imu_.params().gyro_psd_rad2ps * imu_.params().rate_hz;
    states.resize(out.states.size());
    for (std::size_t k = 0; k < out.states.size(); ++k) {
        const stretch::NodeState& n = out.states[k];
        LidarState& s = states[k];
        s.t_s = n.t_s;
        s.q_map_lidar = (n.q_w_b * q_b_l).normalized();
        s.p_map_lidar_m = n.q_w_b * p_b_l + n.p_w_m;
        s.v_map_mps = n.v_w_mps + n.q_w_b * n.omega_b_radps.cross(p_b_l);
        s.omega_lidar_radps = R_l_b * n.omega_b_radps;
        s.cov_v_m2ps2 = k < out.cov_v_m2ps2.size() ? out.cov_v_m2ps2[k] : Eigen::Matrix3d::Zero();
        Eigen::Matrix3d cw = Eigen::Matrix3d::Identity() * gyro_var;
        if (!samples.empty()) {
            const imu::ImuSample& h = samples[imu::held_sample(samples, n.t_s)];
            if (h.gyro_cov_rad2ps2) cw = *h.gyro_cov_rad2ps2;
        }
        s.cov_omega_rad2ps2 = R_l_b * cw * R_l_b.transpose();
    }
}

void Mapper::process(RawScan& scan) {
    const double t_begin = thread_cpu_s();
    ScanReport& rep = report_;
    rep = ScanReport{};
    rep.lidar_scan = scan.index;
    rep.missing_packets = scan.missing_packets;
    rep.points_raw = scan.points.size();
    imu::NavState start;
    if (prev_end_) {
        start = *prev_end_;
    } else if (!initial_state(scan, start)) {
        ++totals_.scans_dropped;
        return;
    }
    const double t_end = static_cast<double>(scan.t_last_ns) * 1e-9;
    if (t_end <= start.t_s) {
        diag_.warn("time-backwards",
                   "scan " + std::to_string(scan.index) + " ends at " + fmt_s(t_end) +
                       ", not after the previous scan's end " + fmt_s(start.t_s) + ": dropped");
        ++totals_.scans_dropped;
        return;
    }
    rep.scan = totals_.scans_processed;
    rep.t_start_s = start.t_s;
    rep.t_end_s = t_end;
    // Points relative to the scan's start (the previous end), then the filter chain.
    work_.resize(scan.points.size());
    for (std::size_t i = 0; i < scan.points.size(); ++i) {
        work_[i].p_m = scan.points[i].p_lidar_m;
        work_[i].t_s = static_cast<double>(scan.points[i].t_ns) * 1e-9 - start.t_s;
        work_[i].intensity = scan.points[i].intensity;
    }
    rep.filter = filters::preprocess(work_, cfg_.filters, filtered_, voxel_scratch_);
    if (rep.filter.non_finite > 0) {
        diag_.warn("non-finite",
                   "scan " + std::to_string(scan.index) + " at " + fmt_s(start.t_s) + ": " +
                       std::to_string(rep.filter.non_finite) + " non-finite points removed");
    }
    const bool empty = filtered_.size() < cfg_.min_scan_points;
    if (empty) {
        diag_.warn("empty-scan",
                   "scan " + std::to_string(scan.index) + " at " + fmt_s(start.t_s) + ": " +
                       std::to_string(filtered_.size()) +
                       " points after the filters: the IMU prior carries the trajectory");
        filtered_.clear();
    }
    const double t_imu = thread_cpu_s();
    rep.time_preprocess_s = t_imu - t_begin;
    imu_.samples_for(start.t_s, t_end, samples_);
    rep.imu_samples = samples_.size();
    const double t_reg = thread_cpu_s();
    rep.time_imu_s = t_reg - t_imu;

    RegistrationInput in;
    in.points = filtered_;
    in.prev_end = start;
    in.t_end_s = t_end;
    in.samples = samples_;
    in.g_w_mps2 = imu_.init()->g_w_mps2();
    try {
        if (empty && map_.size() > 0) {
            map::VoxelMap none;  // an empty reading: the prior, nothing to match
            reg_->register_scan(in, none, reg_out_);
            reg_out_.accepted = false;
            reg_out_.failure = "empty scan";
        } else {
            reg_->register_scan(in, map_, reg_out_);
        }
    } catch (const std::exception& e) {
        diag_.warn("registration",
                   "scan " + std::to_string(scan.index) + " at " + fmt_s(start.t_s) + ": " +
                       e.what() + ": dropped");
        ++totals_.scans_dropped;
        return;
    }
    rep.time_register_s = thread_cpu_s() - t_reg;
    const double t_map = thread_cpu_s();
    static_cast<RegistrationSummary&>(rep) = reg_out_;
    if (!rep.accepted && !empty) {
        ++totals_.scans_failed;
        diag_.warn("registration",
                   "scan " + std::to_string(scan.index) + " at " + fmt_s(start.t_s) +
                       ": ICP failed (" + rep.failure +
                       "): the IMU prior is kept, the scan is not merged");
    }
    if (rep.accepted && !empty) {
        const stretch::NodeState& e = reg_out_.states.back();
        const Eigen::Vector3d viewpoint = e.q_w_b * T_imu_lidar_.translation() + e.p_w_m;
        map_.insert(reg_out_.points_map_m, viewpoint);
        if (totals_.scans_processed % 10 == 9) map_.remove_far(viewpoint, cfg_.map_keep_radius_m);
    }
    rep.time_map_insert_s = thread_cpu_s() - t_map;
    rep.map_points = map_.size();
    to_lidar_states(reg_out_, samples_, rep.states);
    rep.time_map_s = thread_cpu_s() - t_map;
    prev_end_ = reg_out_.states.back().nav();
    imu_.forget_before(prev_end_->t_s);

    ++totals_.scans_processed;
    totals_.icp_iterations += rep.icp.iterations;
    if (rep.stretch_fallback) ++totals_.stretch_fallbacks;
    totals_.time_preprocess_s += rep.time_preprocess_s;
    totals_.time_imu_s += rep.time_imu_s;
    totals_.time_register_s += rep.time_register_s;
    totals_.time_map_s += rep.time_map_s;
    totals_.time_deskew_s += rep.time_deskew_s;
    totals_.time_match_s += rep.icp.time_match_s;
    totals_.time_minimise_s += rep.icp.time_minimise_s;
    totals_.time_place_s += rep.icp.time_place_s;
    totals_.time_stretch_s += rep.stretch_time_s;
    totals_.time_map_insert_s += rep.time_map_insert_s;
    if (on_scan_) on_scan_(rep);
}

bool Mapper::finish() {
    end_gate(imu_gate_);
    end_gate(msop_gate_);
    if (!msop_flushed_) flush_msop();
    settle_rig(true);
    pump(true);
    totals_.missing_packets = assembler_.missing_packets();
    totals_.msop_from_recv = assembler_.packets_from_recv();
    totals_.saave_estimates = imu_.saave_estimates();
    totals_.saave_saturated = imu_.saave_saturated();
    bool ok = true;
    if (totals_.msop == 0) {
        diag_.error("no " + ch_msop_ + " events in the input: nothing to map");
        ok = false;
    }
    if (totals_.imu == 0) {
        diag_.error("no " + ch_imu_ + " events in the input: the mapper needs the IMU");
        ok = false;
    }
    if (ok && totals_.scans_processed == 0) {
        diag_.error("no scan could be processed (" + std::to_string(totals_.scans_assembled) +
                    " assembled, " + std::to_string(totals_.scans_dropped) + " dropped)");
        ok = false;
    }
    return ok;
}

std::vector<std::string> Mapper::degraded_reasons() const {
    std::vector<std::string> r;
    char b[160];
    for (const LinkStream& l : links_) {
        if (l.seq.missing() == 0) continue;
        std::snprintf(
            b,
            sizeof b,
            "%s: %llu messages missing by rigd's seq (%.2f %%, %llu gaps: lost on the link, "
            "in a recording or a damaged log)",
            l.channel.c_str(),
            static_cast<unsigned long long>(l.seq.missing()),
            100.0 * l.seq.missing_share(),
            static_cast<unsigned long long>(l.seq.gap_count()));
        r.emplace_back(b);
    }
    if (totals_.missing_packets > 0)
        r.push_back(std::to_string(totals_.missing_packets) +
                    " lidar packets missing from the scans (header times)");
    if (totals_.imu_damaged > 0)
        r.push_back(std::to_string(totals_.imu_damaged) +
                    " IMU messages damaged (their device frame does not bear them out)");
    // Bound by the first calibration, not by name: the one taken may be the wrong rig's.
    if (totals_.calibration_foreign > 0 && cfg_.bind_rig.empty())
        r.push_back(std::to_string(totals_.calibration_foreign) +
                    " calibrations of a rig other than the first one's (" + totals_.rig_identity +
                    ") ignored: give --rig to say which rig is yours");
    if (totals_.far_time_dropped > 0)
        r.push_back(std::to_string(totals_.far_time_dropped) +
                    " messages dropped with times far from their stream's");
    if (totals_.scans_dropped > 0)
        r.push_back(std::to_string(totals_.scans_dropped) + " scans dropped (no IMU data)");
    return r;
}

}  // namespace tumble::pipeline
