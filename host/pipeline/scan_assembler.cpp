#include "pipeline/scan_assembler.hpp"

#include <algorithm>

namespace tumble::pipeline {

PacketTime packet_base_time(int64_t t_ns, int64_t recv_ns, rs16::ReturnMode mode) {
    if (t_ns != 0) return {t_ns, true};
    return {recv_ns - rs16::packet_duration_ns(mode), false};
}

ScanAssembler::ScanAssembler(const ScanAssemblerParams& params)
    : params_(params), model_(rs16::make_sensor_model(params.decode)) {
    current_.points.reserve(40000);
}

void ScanAssembler::set_difop(const rs16::Difop& difop) {
    model_ = rs16::make_sensor_model(params_.decode, &difop);
    if (forced_resolution_m_) model_.range_resolution_m = *forced_resolution_m_;
    apply_beam_calibration();
    has_difop_ = true;
}

bool ScanAssembler::set_beam_calibration(const std::vector<double>& elevation_deg,
                                         const std::vector<double>& range_offset_m) {
    const auto fits = [](const std::vector<double>& v) {
        return v.empty() || v.size() == rs16::kLasers;
    };
    if (!fits(elevation_deg) || !fits(range_offset_m)) return false;
    beam_elevation_deg_.reset();
    if (!elevation_deg.empty()) {
        beam_elevation_deg_.emplace();
        std::copy(elevation_deg.begin(), elevation_deg.end(), beam_elevation_deg_->begin());
    }
    beam_range_offset_m_.fill(0.0);
    std::copy(range_offset_m.begin(), range_offset_m.end(), beam_range_offset_m_.begin());
    apply_beam_calibration();
    return true;
}

void ScanAssembler::apply_beam_calibration() {
    if (beam_elevation_deg_) model_.angles = rs16::make_vertical_angles(*beam_elevation_deg_, true);
    model_.range_offset_m = beam_range_offset_m_;
}

void ScanAssembler::set_range_resolution(double resolution_m) {
    forced_resolution_m_ = resolution_m;
    model_.range_resolution_m = resolution_m;
}

void ScanAssembler::append(const rs16::MsopPoints& pts,
                           int64_t base_ns,
                           size_t first_block,
                           size_t end_block) {
    // The firing times the blocks cover, valid returns or not: an empty scan still has a span.
    if (first_block < end_block) {
        const int64_t a = base_ns + pts.points[first_block * rs16::kRecordsPerBlock].time_offset_ns;
        const int64_t b =
            base_ns + pts.points[end_block * rs16::kRecordsPerBlock - 1].time_offset_ns;
        if (span_empty_) {
            span_first_ns_ = a;
            span_last_ns_ = b;
            span_empty_ = false;
        }
        span_first_ns_ = std::min(span_first_ns_, a);
        span_last_ns_ = std::max(span_last_ns_, b);
    }
    for (size_t b = first_block; b < end_block; ++b) {
        for (size_t r = 0; r < rs16::kRecordsPerBlock; ++r) {
            const rs16::Point& p = pts.points[b * rs16::kRecordsPerBlock + r];
            if (!p.valid) continue;
            TimedPoint tp;
            tp.p_lidar_m = Eigen::Vector3d(p.x_m, p.y_m, p.z_m);
            tp.t_ns = base_ns + p.time_offset_ns;
            tp.intensity = static_cast<float>(p.intensity);
            if (current_.points.empty()) {
                current_.t_first_ns = current_.t_last_ns = tp.t_ns;
            } else {
                current_.t_first_ns = std::min(current_.t_first_ns, tp.t_ns);
                current_.t_last_ns = std::max(current_.t_last_ns, tp.t_ns);
            }
            current_.points.push_back(tp);
        }
    }
}

void ScanAssembler::close(RawScan& done, bool& completed) {
    if (started_) {
        current_.index = next_index_++;
        std::swap(done.points, current_.points);
        done.index = current_.index;
        done.t_first_ns = done.points.empty() ? span_first_ns_ : current_.t_first_ns;
        done.t_last_ns = done.points.empty() ? span_last_ns_ : current_.t_last_ns;
        done.packets = current_.packets;
        done.missing_packets = current_.missing_packets;
        completed = true;
    }
    started_ = true;
    span_empty_ = true;
    current_.points.clear();
    current_.packets = 0;
    current_.missing_packets = 0;
}

PacketStatus ScanAssembler::add(const MsopIn& in,
                                RawScan& done,
                                bool& completed,
                                rs16::DecodeStatus* decode_status) {
    completed = false;
    const rs16::DecodeStatus st = rs16::decode_msop(in.data, raw_);
    if (decode_status) *decode_status = st;
    if (st != rs16::DecodeStatus::kOk) return PacketStatus::kDecodeError;
    const PacketTime pt = packet_base_time(in.t_ns, in.recv_ns, model_.mode);
    if (last_base_ns_ && pt.base_ns < *last_base_ns_ - params_.backwards_tolerance_ns) {
        return PacketStatus::kTimeBackwards;
    }
    last_base_ns_ = pt.base_ns;
    ++packets_;
    if (!pt.from_sync) ++packets_from_recv_;
    rs16::convert_msop(raw_, model_, pts_);
    const rs16::SplitResult split =
        splitter_.feed(raw_, pts_.header_utc_ns, model_.mode, in.judged);
    current_.missing_packets += split.missing_packets + in.link_missing_before;
    // A scan that grew too long (stalled motor, a jump of the clock) is closed here.
    const auto max_ns = static_cast<int64_t>(params_.max_scan_duration_s * 1e9);
    if (!current_.points.empty() && pt.base_ns - current_.t_first_ns > max_ns) {
        close(done, completed);
    }
    if (split.new_scan_block < 0 || completed) {
        append(pts_, pt.base_ns, 0, rs16::kBlocks);
        ++current_.packets;
        return PacketStatus::kOk;
    }
    const auto cut = static_cast<size_t>(split.new_scan_block);
    append(pts_, pt.base_ns, 0, cut);
    ++current_.packets;
    close(done, completed);
    append(pts_, pt.base_ns, cut, rs16::kBlocks);
    ++current_.packets;
    return PacketStatus::kOk;
}

}  // namespace tumble::pipeline
