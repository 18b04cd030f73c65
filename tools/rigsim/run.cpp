#include "run.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <span>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <variant>

#include "capture/serial_capture.hpp"
#include "config/writer.hpp"
#include "daemon/replay.hpp"
#include "lcm/channels.hpp"
#include "lcm/schema.hpp"
#include "pcap/pcap.hpp"
#include "rig/calibration_t.hpp"
#include "rig/imu_sample_t.hpp"
#include "rig/lidar_packet_t.hpp"
#include "rig/rig.hpp"
#include "rig/rig_file.hpp"
#include "rig/rig_lcm.hpp"
#include "rs16/difop.hpp"
#include "rs16/msop.hpp"
#include "rs16/scan.hpp"
#include "vn100/vn_binary.hpp"
#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

namespace tumble::rigsim {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

int64_t mono_ns(double t_s) { return kMonoStartNs + static_cast<int64_t>(std::llround(t_s * 1e9)); }

// USB-serial delivery (docs/rigsim.md "Latency"): bytes leave the device at the baud rate
// (8N1: 10 bits a byte); the adapter hands what it holds to the host at each 1 ms USB poll
// (FTDI latency timer 1 ms, at most 62 data bytes a packet); the host reads it after a floor
// plus an exponential scheduling jitter.
struct SerialLink {
    double baud = 115200.0;
    double usb_period_s = 1e-3;
    double usb_phase_s = 0.0;
    double host_floor_s = 30e-6;
    double host_jitter_mean_s = 50e-6;
    size_t max_usb_bytes = 62;
};

struct SerialFrame {
    double t_depart_s;
    std::vector<uint8_t> bytes;
    int64_t recv_ns = 0;  // filled: the chunk that completed the frame
};

std::vector<SerialChunkOut> deliver_serial(const SerialLink& L,
                                           std::vector<SerialFrame>* frames,
                                           Rng* rng) {
    struct B {
        double t;
        uint8_t v;
        size_t frame;
        bool last;
    };
    std::vector<B> bytes;
    const double byte_s = 10.0 / L.baud;
    double line_free = -1e9;
    for (size_t f = 0; f < frames->size(); ++f) {
        SerialFrame& fr = (*frames)[f];
        const double start = std::max(fr.t_depart_s, line_free);
        for (size_t i = 0; i < fr.bytes.size(); ++i)
            bytes.push_back({start + static_cast<double>(i + 1) * byte_s,
                             fr.bytes[i],
                             f,
                             i + 1 == fr.bytes.size()});
        line_free = start + static_cast<double>(fr.bytes.size()) * byte_s;
    }
    std::vector<SerialChunkOut> chunks;
    size_t i = 0;
    int64_t prev = 0;
    while (i < bytes.size()) {
        const double m = std::ceil((bytes[i].t - L.usb_phase_s) / L.usb_period_s);
        const double tp = L.usb_phase_s + m * L.usb_period_s;
        SerialChunkOut c;
        int64_t recv = mono_ns(tp + L.host_floor_s + rng->exponential(L.host_jitter_mean_s));
        recv = std::max(recv, prev + 1000);
        prev = recv;
        c.recv_ns = recv;
        while (i < bytes.size() && bytes[i].t <= tp && c.bytes.size() < L.max_usb_bytes) {
            c.bytes.push_back(bytes[i].v);
            if (bytes[i].last) (*frames)[bytes[i].frame].recv_ns = recv;
            ++i;
        }
        if (c.bytes.empty()) {  // a byte exactly on the boundary: next poll
            bytes[i].t += 1e-9;
            continue;
        }
        chunks.push_back(std::move(c));
    }
    return chunks;
}

// Xsens StatusWord (docs/protocols/xbus.md §1.5): self-test, filter valid (cleared while a sensor
// clips), clip flags 8-13 and the clipping indication 19.
uint32_t xsens_status(const ImuOutput& o) {
    uint32_t w = 0x1u;
    bool any = false;
    for (int a = 0; a < 3; ++a) {
        if (o.accel_clip[a]) w |= 1u << (8 + a);
        if (o.gyro_clip[a]) w |= 1u << (11 + a);
        any = any || o.accel_clip[a] || o.gyro_clip[a];
    }
    if (any)
        w |= 1u << 19;
    else
        w |= 0x2u;
    return w;
}

uint16_t vn_senssat(const ImuOutput& o) {  // vn100.md §2.3 SensSat: accel 3-5, gyro 6-8
    uint16_t s = 0;
    for (int a = 0; a < 3; ++a) {
        if (o.accel_clip[a]) s = static_cast<uint16_t>(s | (1u << (3 + a)));
        if (o.gyro_clip[a]) s = static_cast<uint16_t>(s | (1u << (6 + a)));
    }
    return s;
}

std::vector<uint8_t> mti30_frame(const ImuOutput& o) {
    xbus::MtData2 m;
    m.set(xbus::Field::kPacketCounter);
    m.packet_counter = static_cast<uint16_t>(o.index & 0xFFFF);
    m.set(xbus::Field::kSampleTimeFine);
    // 10 kHz ticks, wrapping after a day on the 10-series (docs/protocols/xbus.md §1.4)
    m.sample_time_fine = static_cast<uint32_t>(
        static_cast<int64_t>(std::floor(o.device_time_s * 1e4)) % 864000000LL);
    m.set(xbus::Field::kStatusWord);
    m.status_word = xsens_status(o);
    m.set(xbus::Field::kAcceleration);
    m.set(xbus::Field::kRateOfTurn);
    for (size_t a = 0; a < 3; ++a) {
        m.r(xbus::Field::kAcceleration).v[a] = o.accel_mps2[static_cast<int>(a)];
        m.r(xbus::Field::kRateOfTurn).v[a] = o.gyro_radps[static_cast<int>(a)];
    }
    uint8_t payload[256];
    const size_t n = xbus::encode_mtdata2(m, payload);
    std::vector<uint8_t> frame(xbus::frame_bytes_for(n));
    const size_t k =
        xbus::encode_frame(xbus::mid::kMtData2, std::span<const uint8_t>(payload, n), frame);
    frame.resize(k);
    return frame;
}

std::vector<uint8_t> vn100_frame(const ImuOutput& o) {
    vn100::Packet p;
    p.sel.add(vn100::kCommon,
              vn100::common::kTimeStartup | vn100::common::kAngularRate | vn100::common::kAccel);
    p.sel.add(vn100::kImu, vn100::imu::kSensSat);
    p.common.time_startup_ns = static_cast<uint64_t>(std::llround(o.device_time_s * 1e9));
    for (int a = 0; a < 3; ++a) {
        p.common.angular_rate_radps[a] = static_cast<float>(o.gyro_radps[a]);
        p.common.accel_mps2[a] = static_cast<float>(o.accel_mps2[a]);
    }
    p.imu.sens_sat = vn_senssat(o);
    std::vector<uint8_t> frame(vn100::packet_size(p.sel));
    frame.resize(vn100::encode_packet(p, frame));
    return frame;
}

void append(std::vector<uint8_t>* out, const std::string& s) {
    out->insert(out->end(), s.begin(), s.end());
}

std::vector<uint8_t> pcd_binary(const std::vector<Eigen::Vector3f>& pts) {
    std::vector<uint8_t> out;
    append(&out,
           "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\n"
           "SIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " +
               std::to_string(pts.size()) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
               std::to_string(pts.size()) + "\nDATA binary\n");
    const size_t h = out.size();
    out.resize(h + pts.size() * 12);
    for (size_t i = 0; i < pts.size(); ++i)
        for (int a = 0; a < 3; ++a) {
            const float v = pts[i][a];
            std::memcpy(
                &out[h + i * 12 + static_cast<size_t>(a) * 4], &v, 4);  // little-endian host
        }
    return out;
}

// The rig as the rest of the system describes it (common/rig): the one source of both the
// calibration message in run.lcm and the rigd.toml of the run folder.
rigspec::Rig rig_spec(const RigParams& rig, const ImuSpec& mti, const ImuSpec& vn) {
    rigspec::Rig r;
    r.name = rig.name;
    r.com_rig_m = rig.com_rig_m;
    r.mass_kg = rig.mass_kg;
    const auto pose = [](const char* name, const Pose& T) {
        return rigspec::SensorPose{name, T.t, T.q, ""};
    };
    r.sensors = {pose("rs16", rig.T_rig_lidar),
                 pose("mti30", rig.T_rig_mti30),
                 pose("vn100", rig.T_rig_vn100)};
    r.imus.clear();
    for (const ImuSpec* s : {&mti, &vn}) {
        rigspec::ImuCalib c;
        c.name = s->name;
        c.gyro_saturation_radps = s->gyro_clip_radps;
        c.accel_saturation_mps2 = s->accel_clip_mps2;
        c.gyro_noise_density = s->gyro_noise_density;
        c.accel_noise_density = s->accel_noise_density;
        c.gyro_bias_walk = s->gyro_bias_walk;
        c.accel_bias_walk = s->accel_bias_walk;
        c.rate_hz = s->rate_hz;
        r.imus.push_back(c);
    }
    r.lidar_rpm = 600.0;
    r.lidar_range_resolution_m = 0.005;  // the MSOP packets' (DIFOP TOP_FRM not a 1 cm code)
    cage_box_lidar(rig, &r.cage_min_lidar_m, &r.cage_max_lidar_m);
    return r;
}

// rigd's configuration for this simulated rig (firmware/daemon/config.hpp; docs/rigsim.md):
// the rig file's tables written by the code every reader shares (rigspec::rig_to_toml), then
// the device tables. What rigd publishes from it is the calibration run.lcm starts with. The
// device paths, the LCM URL and the log folder belong to whoever runs rigd against the replay.
std::string rigd_toml(const rigspec::Rig& r,
                      uint64_t seed,
                      const std::string& suite,
                      bool sync_device_clocks) {
    config::Writer w;
    w.set("rs16.enabled", true);
    w.set("rs16.sync_device_clock", sync_device_clocks);
    w.set("rs16.lidar_address", std::string("127.0.0.1"));  // rigreplay sends from here
    w.set("rs16.msop_port", int64_t{6699});
    w.set("rs16.difop_port", int64_t{7788});
    w.set("rs16.ucwp_port", int64_t{7789});  // where rigreplay's fake listens
    for (const rigspec::ImuCalib& c : r.imus) {
        // the simulated serial link runs at 115200 baud (run.cpp SerialLink); faster output
        // needs rigd's baud check to pass (60 B a frame, 10 bits a byte, 90 %)
        const int64_t baud = c.rate_hz * 600.0 <= 115200 * 0.9 ? 115200 : 460800;
        w.set(c.name + ".enabled", true);
        w.set(c.name + ".device", "/tmp/rigsim-" + c.name);
        w.set(c.name + ".baud", baud);
        w.set(c.name + ".sync_device_clock", sync_device_clocks);
    }
    w.set("lcm.url", std::string("udpm://239.255.76.67:7667?ttl=0"));
    w.set("log.enabled", true);
    w.set("log.dir", std::string("/tmp/rigd-logs"));
    w.set("can.enabled", false);
    std::ostringstream t;
    t << "# rigd configuration of the simulated rig (rigsim " << suite << " seed " << seed
      << ", docs/rigsim.md).\n"
         "# The rig tables ([rig], [rig.*]: docs/rig.md \"The rig file\") are the simulation's:\n"
         "# rigd publishes from them the calibration_t that run.lcm starts with.\n"
         "# The caller sets: mti30.device, vn100.device (rigreplay's pty links), lcm.url,\n"
         "# log.dir (the values below are /tmp paths and the local multicast).\n"
         "# Check: rigd --check-config rigd.toml\n\n"
      << rigspec::rig_to_toml(r) << "\n"
      << w.str();
    return t.str();
}

// ---- run.yaml, through yaml-cpp ----------------------------------------------------------
// yaml-cpp 0.7 writes a double with 17 significant digits (0.1 as 0.10000000000000001), so
// each float goes in as its text: the shortest that reads back as the same double, with a '.'
// so that YAML 1.1 readers (PyYAML) also take it as a float (7 -> 7.0, 1e-05 -> 1.0e-05).
std::string yaml_float(double v) {
    if (std::isnan(v)) return ".nan";
    if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
    // Plain digits in the range people read them (400000.0, not 4e+05), powers of ten beyond.
    const double a = std::fabs(v);
    const auto form = a == 0.0 || (a >= 1e-4 && a < 1e16) ? std::chars_format::fixed
                                                          : std::chars_format::scientific;
    char b[48];
    const std::string text(b, std::to_chars(b, b + sizeof b, v, form).ptr);
    const size_t e = std::min(text.find('e'), text.size());
    std::string mantissa = text.substr(0, e);
    if (mantissa.find('.') == std::string::npos) mantissa += ".0";
    return mantissa + text.substr(e);
}

void put_floats(YAML::Emitter& y, std::initializer_list<double> v) {
    y << YAML::Flow << YAML::BeginSeq;
    for (double x : v) y << yaml_float(x);
    y << YAML::EndSeq;
}
void put_vec(YAML::Emitter& y, const Vec3& v) { put_floats(y, {v.x(), v.y(), v.z()}); }
void put_float(YAML::Emitter& y, const char* key, double v) {
    y << YAML::Key << key << YAML::Value << yaml_float(v);
}
void put_pose(YAML::Emitter& y, const char* key, const Pose& T) {
    y << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
    y << YAML::Key << "p_m" << YAML::Value;
    put_vec(y, T.t);
    y << YAML::Key << "q_wxyz" << YAML::Value;
    put_floats(y, {T.q.w(), T.q.x(), T.q.y(), T.q.z()});
    y << YAML::EndMap;
}

void put_rig(YAML::Emitter& y, const RigParams& rig) {
    y << YAML::Key << "rig" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "name" << YAML::Value << rig.name;
    put_float(y, "mass_kg", rig.mass_kg);
    y << YAML::Key << "com_rig_m" << YAML::Value;
    put_vec(y, rig.com_rig_m);
    const Mat3& I = rig.inertia_com_kgm2;
    y << YAML::Key << "inertia_com_kgm2" << YAML::Value;
    put_floats(y, {I(0, 0), I(0, 1), I(0, 2), I(1, 1), I(1, 2), I(2, 2)});
    y << YAML::Comment("xx xy xz yy yz zz");
    y << YAML::Key << "cage" << YAML::Value << (rig.cage == CageShape::kBox ? "box" : "sphere");
    put_float(y, "cage_half_m", rig.cage_half_m);
    Vec3 cmin, cmax;
    cage_box_lidar(rig, &cmin, &cmax);
    y << YAML::Key << "cage_box_lidar_m" << YAML::Value << YAML::Flow << YAML::BeginMap;
    y << YAML::Key << "min" << YAML::Value;
    put_vec(y, cmin);
    y << YAML::Key << "max" << YAML::Value;
    put_vec(y, cmax);
    y << YAML::EndMap << YAML::EndMap;
    y << YAML::Key << "extrinsics" << YAML::Comment("T_rig_sensor") << YAML::Value
      << YAML::BeginMap;
    put_pose(y, "rs16", rig.T_rig_lidar);
    put_pose(y, "mti30", rig.T_rig_mti30);
    put_pose(y, "vn100", rig.T_rig_vn100);
    y << YAML::EndMap;
}

void put_imu(YAML::Emitter& y, const ImuModel& m) {
    const ImuSpec& s = m.spec();
    y << YAML::Key << s.name << YAML::Value << YAML::Flow << YAML::BeginMap;
    put_float(y, "rate_hz", s.rate_hz);
    put_float(y, "gyro_clip_radps", s.gyro_clip_radps);
    put_float(y, "accel_clip_mps2", s.accel_clip_mps2);
    put_float(y, "gyro_noise_density", s.gyro_noise_density);
    put_float(y, "accel_noise_density", s.accel_noise_density);
    put_float(y, "gyro_bw_hz", s.gyro_bw_hz);
    put_float(y, "accel_bw_hz", s.accel_bw_hz);
    put_float(y, "clock_drift_ppm", m.drift() * 1e6);
    y << YAML::EndMap;
}

void put_sensors(YAML::Emitter& y, const ImuModel& mti, const ImuModel& vn) {
    y << YAML::Key << "sensors" << YAML::Value << YAML::BeginMap;
    put_imu(y, mti);
    put_imu(y, vn);
    y << YAML::Key << "rs16" << YAML::Value << YAML::Flow << YAML::BeginMap;
    y << YAML::Key << "rpm" << YAML::Value << 600;
    put_float(y, "range_resolution_m", 0.005);
    put_float(y, "max_range_m", 150.0);
    y << YAML::Key << "noise" << YAML::Value << "uniform +-0.02 m";
    y << YAML::Key << "ip" << YAML::Value << "192.168.1.200 -> 192.168.1.102";
    y << YAML::Key << "ports" << YAML::Value << YAML::Flow << YAML::BeginSeq << 6699 << 7788
      << YAML::EndSeq;
    y << YAML::EndMap << YAML::EndMap;
}

void put_scene(YAML::Emitter& y, const SceneFacts& facts) {
    y << YAML::Key << "scene" << YAML::Value << YAML::BeginMap;
    for (const SceneFact& f : facts) {
        y << YAML::Key << f.key << YAML::Value;
        std::visit(
            [&y](const auto& v) {
                using T = std::decay_t<decltype(v)>;
                if constexpr (std::is_same_v<T, double>) {
                    y << yaml_float(v);
                } else if constexpr (std::is_same_v<T, std::vector<double>>) {
                    y << YAML::Flow << YAML::BeginSeq;
                    for (double x : v) y << yaml_float(x);
                    y << YAML::EndSeq;
                } else {
                    y << v;
                }
            },
            f.value);
    }
    y << YAML::EndMap;
}

void put_statistics(YAML::Emitter& y, const RunStats& st) {
    y << YAML::Key << "statistics" << YAML::Value << YAML::BeginMap;
    put_float(y, "duration_s", st.duration_s);
    put_float(y, "max_accel_mps2", st.max_accel_mps2);
    put_float(y, "max_accel_axis_mps2", st.max_accel_axis_mps2);
    put_float(y, "max_accel_true_mps2", st.max_accel_true_mps2);
    put_float(y, "max_omega_radps", st.max_omega_radps);
    y << YAML::Key << "mti30_sat_episodes" << YAML::Value << st.mti30_sat_episodes;
    put_float(y, "mti30_sat_time_s", st.mti30_sat_time_s);
    y << YAML::Key << "vn100_accel_clip_samples" << YAML::Value << st.vn100_accel_clip_samples;
    put_float(y, "rest_s", st.rest_s);
    put_float(y, "displacement_m", st.displacement_m);
    y << YAML::Key << "msop_packets" << YAML::Value << st.msop_packets;
    y << YAML::EndMap;
}

// run.yaml's `calibration_error`: what the log's calibration got wrong (measured - true).
void put_calibration_error(YAML::Emitter& y, bool measured, bool sync, const CalibrationError& e) {
    y << YAML::Key << "calibration" << YAML::Value << (measured ? "measured" : "exact");
    y << YAML::Key << "timing" << YAML::Value << (sync ? "sync" : "receive");
    y << YAML::Key << "calibration_error" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "com_m" << YAML::Value;
    put_vec(y, e.com_m);
    for (const SensorCalibrationError& s : e.sensors) {
        y << YAML::Key << s.name << YAML::Value << YAML::Flow << YAML::BeginMap;
        y << YAML::Key << "p_m" << YAML::Value;
        put_vec(y, s.p_m);
        y << YAML::Key << "rot_deg" << YAML::Value;
        put_vec(y, s.rot_deg);
        y << YAML::EndMap;
    }
    y << YAML::EndMap;
}

// run.yaml (docs/rigsim.md): the seed, rig, sensors, scene parameters and statistics.
std::string run_yaml(const Scenario& sc,
                     const ImuModel& mti,
                     const ImuModel& vn,
                     const RunStats& st,
                     bool measured,
                     bool sync,
                     const CalibrationError& cal_err) {
    YAML::Emitter y;
    y << YAML::Comment("rigsim run (docs/rigsim.md)") << YAML::BeginMap;
    y << YAML::Key << "suite" << YAML::Value << sc.suite;
    y << YAML::Key << "seed" << YAML::Value << sc.seed;
    y << YAML::Key << "clock_monotonic_start_s" << YAML::Value << kMonoStartNs / 1000000000LL;
    put_rig(y, sc.rig);
    put_calibration_error(y, measured, sync, cal_err);
    put_sensors(y, mti, vn);
    put_scene(y, sc.description);
    put_statistics(y, st);
    y << YAML::EndMap << YAML::Newline;
    return y.c_str();
}

// ---- IMUs and truth streams at the physics rate --------------------------------------

ImuSpec at_rate(ImuSpec s, double rate_hz) {
    s.rate_hz = rate_hz;
    return s;
}

// The two IMU models of a run and their output samples: the serial streams are built from the
// samples, run.yaml reports the models (their clock drifts too).
struct ImuStreams {
    ImuStreams(const Scenario& sc, const RunOptions& opt)
        : s_mti(at_rate(ImuSpec::mti30(opt.mti30_gyro_clip_radps), opt.imu_rate_hz)),
          s_vn(at_rate(ImuSpec::vn100(), opt.imu_rate_hz)),
          mti(s_mti, sc.rig.T_rig_mti30, 1.0 / sc.dt_s, sc.seed, 11),
          vn(s_vn, sc.rig.T_rig_vn100, 1.0 / sc.dt_s, sc.seed, 12) {}
    ImuSpec s_mti, s_vn;
    ImuModel mti, vn;
    std::vector<ImuOutput> o_mti, o_vn;
};

struct ImuTruth {  // the true rates and specific forces at both IMUs, in their frames
    Vec3 w_mti_radps, f_mti_mps2, w_vn_radps, f_vn_mps2;
};

// printf's %.<digits>f of each value, each after sep.
void append_fixed(std::string* out, char sep, int digits, std::initializer_list<double> values) {
    char b[64];
    for (double v : values) {
        std::snprintf(b, sizeof b, "%c%.*f", sep, digits, v);
        *out += b;
    }
}
void append_fixed(std::string* out, char sep, int digits, const Vec3& v) {
    append_fixed(out, sep, digits, {v.x(), v.y(), v.z()});
}
void append_time_s(std::string* out, double t_s) {
    char b[64];
    std::snprintf(b, sizeof b, "%.6f", t_s);
    *out += b;
}

// truth.tum: the lidar's pose in the world (TUM: t x y z qx qy qz qw).
void append_truth_pose(double t_s, const Pose& T_w_lidar, std::string* tum) {
    append_time_s(tum, t_s);
    append_fixed(tum, ' ', 6, T_w_lidar.t);
    const Quat& q = T_w_lidar.q;
    append_fixed(tum, ' ', 9, {q.x(), q.y(), q.z(), q.w()});
    *tum += '\n';
}

constexpr const char* kTruthOmegaHeader =
    "t_s,w_mti30_x,w_mti30_y,w_mti30_z,w_vn100_x,w_vn100_y,w_vn100_z,w_lidar_x,w_lidar_y,"
    "w_lidar_z,f_mti30_x,f_mti30_y,f_mti30_z,f_vn100_x,f_vn100_y,f_vn100_z\n";

void append_truth_omega(double t_s,
                        const ImuTruth& tr,
                        const Vec3& w_lidar_radps,
                        std::string* csv) {
    append_time_s(csv, t_s);
    for (const Vec3* w : {&tr.w_mti_radps, &tr.w_vn_radps, &w_lidar_radps})
        append_fixed(csv, ',', 6, *w);
    for (const Vec3* f : {&tr.f_mti_mps2, &tr.f_vn_mps2}) append_fixed(csv, ',', 5, *f);
    *csv += '\n';
}

// Every physics step goes through both IMU models; the truth streams are thinned to ~1 kHz.
void simulate_imus_and_truth(const Scenario& sc, ImuStreams* imus, RunOutput* out) {
    const RigParams& rig = sc.rig;
    RunStats& st = out->stats;
    std::string tum, csv = kTruthOmegaHeader;
    tum.reserve(sc.traj.size() * 12);
    const double fs = 1.0 / sc.dt_s;
    const size_t truth_every = std::max<size_t>(1, static_cast<size_t>(std::llround(fs / 1000.0)));
    for (size_t k = 0; k < sc.traj.size(); ++k) {
        const Kinematics& K = sc.traj[k];
        ImuTruth tr;
        imu_truth(K, rig, rig.T_rig_mti30, &tr.w_mti_radps, &tr.f_mti_mps2);
        imu_truth(K, rig, rig.T_rig_vn100, &tr.w_vn_radps, &tr.f_vn_mps2);
        imus->mti.push(K.t_s, tr.w_mti_radps, tr.f_mti_mps2, &imus->o_mti);
        imus->vn.push(K.t_s, tr.w_vn_radps, tr.f_vn_mps2, &imus->o_vn);
        st.max_omega_radps = std::max(st.max_omega_radps, K.s.w_radps.norm());
        st.max_accel_true_mps2 = std::max(st.max_accel_true_mps2, tr.f_mti_mps2.norm());
        if (k % truth_every != 0) continue;
        const double tm = static_cast<double>(mono_ns(K.t_s)) * 1e-9;
        const Pose T_w_rig{K.s.q, K.s.p_m - K.s.q * rig.com_rig_m};
        const Pose T_w_l = T_w_rig * rig.T_rig_lidar;
        append_truth_pose(tm, T_w_l, &tum);
        const Vec3 wl = rig.T_rig_lidar.q.conjugate() * K.s.w_radps;
        append_truth_omega(tm, tr, wl, &csv);
    }
    out->files["truth.tum"].assign(tum.begin(), tum.end());
    out->files["truth_omega.csv"].assign(csv.begin(), csv.end());
}

// The statistics of run.yaml that the trajectory's ends and the IMU samples give.
void motion_and_imu_statistics(const Scenario& sc, const ImuStreams& imus, RunStats* st) {
    st->duration_s = sc.traj.back().t_s;
    st->rest_s = sc.t_rest_s;
    st->displacement_m = (sc.traj.back().s.p_m - sc.traj.front().s.p_m).norm();
    bool in_ep = false;
    for (const ImuOutput& o : imus.o_mti) {
        const bool sat = o.gyro_clip[0] || o.gyro_clip[1] || o.gyro_clip[2];
        if (sat) st->mti30_sat_time_s += 1.0 / imus.s_mti.rate_hz;
        if (sat && !in_ep) ++st->mti30_sat_episodes;
        in_ep = sat;
    }
    for (const ImuOutput& o : imus.o_vn) {
        st->max_accel_mps2 = std::max(st->max_accel_mps2, o.accel_mps2.norm());
        st->max_accel_axis_mps2 =
            std::max(st->max_accel_axis_mps2, o.accel_mps2.cwiseAbs().maxCoeff());
        if (o.accel_clip[0] || o.accel_clip[1] || o.accel_clip[2]) ++st->vn100_accel_clip_samples;
    }
}

// ---- serial streams: frames leave after the window and the device's processing ---------

struct SerialDevice {
    bool xsens;     // MTi-30 (Xbus MTData2); else VN-100 (binary output)
    double proc_s;  // from the end of the sample's window to the frame's first byte
    const char* file;
};
constexpr SerialDevice kMti30Serial{true, 0.4e-3, "mti30.cap"};
constexpr SerialDevice kVn100Serial{false, 0.3e-3, "vn100.cap"};

std::vector<SerialFrame> serial_frames(const std::vector<ImuOutput>& outs,
                                       const SerialDevice& dev) {
    std::vector<SerialFrame> frames;
    for (const ImuOutput& o : outs) {
        if (o.t_end_s < 0.0) continue;
        frames.push_back({o.t_end_s + dev.proc_s, dev.xsens ? mti30_frame(o) : vn100_frame(o), 0});
    }
    return frames;
}

// One device's .cap file, and the true instants of its frames' samples (in memory, for the
// tests); lat is shared by both devices, so the order of the calls is part of the run's bytes.
void simulate_serial(const std::vector<ImuOutput>& outs,
                     const SerialDevice& dev,
                     Rng* lat,
                     RunOutput* out) {
    std::vector<SerialFrame> frames = serial_frames(outs, dev);
    SerialLink L;
    L.usb_phase_s = lat->uniform(0.0, 1e-3);
    const std::vector<SerialChunkOut> chunks = deliver_serial(L, &frames, lat);
    capture::Writer w;
    for (const SerialChunkOut& c : chunks) w.append(c.recv_ns, c.bytes);
    out->files[dev.file] = w.bytes();
    std::vector<int64_t>& truth = dev.xsens ? out->mti30_true_ns : out->vn100_true_ns;
    for (const ImuOutput& o : outs)
        if (o.t_end_s >= 0.0) truth.push_back(mono_ns(o.t_center_s));
}

// ---- RS-16 ------------------------------------------------------------------------------

// The RS-16's UDP packets as the host receives them: rs16.pcap (receive stamps in ns) and
// the true instants of each MSOP's first firing (in memory, for the tests). Network: 1290-byte
// frame at 100 Mbit/s (103 µs), then switch, NIC and kernel (floor 40 µs) plus an exponential
// jitter (mean 30 µs); FIFO.
class Rs16Stream {
  public:
    explicit Rs16Stream(uint64_t seed, std::vector<int64_t>* msop_true_ns)
        : net_(seed, 31), pw_(pcap::TimeResolution::kNano), msop_true_ns_(msop_true_ns) {
        spec_.src_mac = {0x40, 0x2C, 0x76, 0x08, 0x4A, 0xCC};
        spec_.dst_mac = {0xDC, 0xA6, 0x32, 0x11, 0x22, 0x33};
    }
    std::span<uint8_t, rs16::kPacketBytes> payload() { return buf_; }
    // Sends the payload as it stands: a MSOP (t_first_s: its first firing) or a DIFOP.
    void emit(double t_depart_s, bool msop, double t_first_s);
    const std::vector<uint8_t>& pcap_bytes() const { return pw_.bytes(); }

  private:
    static constexpr double kWireS = 1290.0 * 8.0 / 100e6, kFloorS = 40e-6, kJitterS = 30e-6;
    Rng net_;
    pcap::Writer pw_;
    std::vector<int64_t>* msop_true_ns_;
    pcap::UdpFrameSpec spec_;
    std::array<uint8_t, rs16::kPacketBytes> buf_{};
    int64_t prev_recv_ = 0, packets_ = 0;
};

void Rs16Stream::emit(double t_depart_s, bool msop, double t_first_s) {
    int64_t recv = mono_ns(t_depart_s + kWireS + kFloorS + net_.exponential(kJitterS));
    recv = std::max(recv, prev_recv_ + static_cast<int64_t>(kWireS * 1e9));
    prev_recv_ = recv;
    spec_.src_port = spec_.dst_port = msop ? 6699 : 7788;
    spec_.ip_id = static_cast<uint16_t>(packets_);
    pw_.append_udp(recv, spec_, buf_);
    if (msop) msop_true_ns_->push_back(mono_ns(t_first_s));
    ++packets_;
}

void encode_difop_at(const LidarModel& lidar,
                     double t_s,
                     std::span<uint8_t, rs16::kPacketBytes> out) {
    rs16::Difop d;
    d.mot_spd_rpm = 600;
    d.cur_rpm = 600;
    d.eth_raw = rs16::build_eth({{192, 168, 1, 200},
                                 {192, 168, 1, 102},
                                 {0x40, 0x2C, 0x76, 0x08, 0x4A, 0xCC},
                                 {6699, 6699, 7788, 7788}});
    d.top_frm = {0x06, 0x23, 0x06, 0x06, 0xA0};  // not a 1 cm code: 0.5 cm
    d.bot_frm = {0x08, 0x02, 0x09, 0x01, 0xF0};
    d.return_mode_byte = 1;
    std::array<double, 16> el{};
    for (size_t i = 0; i < 16; ++i) el[i] = lidar.params().elevation_deg[i];
    d.vert_angle_raw = rs16::vert_angles_to_raw(el);
    if (auto y = rs16::utc_ns_to_ymd(lidar.utc_ns(t_s))) d.utc_time = *y;
    rs16::encode_difop(d, out);
}

void encode_msop_of(const LidarModel& lidar,
                    const LidarPacket& lp,
                    std::span<uint8_t, rs16::kPacketBytes> out) {
    rs16::MsopBuildInput in;
    in.header_utc_ns = lp.header_utc_ns;
    in.start_azimuth_cdeg = lp.azimuth0_deg * 100.0;
    in.block_step_cdeg = lidar.block_step_cdeg();
    in.range_resolution_m = lidar.params().range_resolution_m;
    in.range_m = lp.range_m;
    in.intensity = lp.intensity;
    rs16::encode_msop(rs16::build_msop(in), out);
}

// Without the lidar, rs16.pcap is a capture with no packets.
void simulate_rs16(const Scenario& sc, const RunOptions& opt, RunOutput* out) {
    Rs16Stream stream(sc.seed, &out->msop_true_ns);
    if (opt.lidar) {
        LidarModel lidar(LidarParams{}, sc, sc.seed);
        double next_difop = lidar.firing_time(0, 0, 0) + 0.5;
        LidarPacket lp;
        for (int64_t n = 0; lidar.packet(n, &lp); ++n) {
            const double t_depart = lp.t_first_s + kPacketS;
            if (t_depart >= next_difop) {  // DIFOP once a second
                encode_difop_at(lidar, next_difop, stream.payload());
                stream.emit(next_difop, false, next_difop);
                next_difop += 1.0;
            }
            encode_msop_of(lidar, lp, stream.payload());
            stream.emit(t_depart, true, lp.t_first_s);
            ++out->stats.msop_packets;
        }
        out->stats.rays = lidar.rays_cast();
    }
    out->files["rs16.pcap"] = stream.pcap_bytes();
}

// ---- scene and run.yaml ------------------------------------------------------------------

// scene.pcd reaches as far as the lidar does, so that the map's every point can be judged
// against it (docs/slam-evaluation.md "Definitions"): on the TIGS hill returns come from up to
// ~65 m (80 m kept, 0.15 m grid: within 0.11 m of any surface point, under the 0.25 m overlap
// threshold), the HRMC room is within 25 m (0.1 m grid).
void write_scene(const Scenario& sc, RunOutput* out) {
    std::vector<Eigen::Vector2d> keep;
    for (size_t k = 0; k < sc.traj.size(); k += 2000) keep.push_back(sc.traj[k].s.p_m.head<2>());
    keep.push_back(sc.traj.back().s.p_m.head<2>());
    const bool tigs = sc.suite == "tigs";
    out->files["scene.pcd"] =
        pcd_binary(sc.world.sample_surfaces(tigs ? 0.15 : 0.1, keep, tigs ? 80.0 : 25.0));
}

void write_run_yaml_and_rigd_toml(const Scenario& sc,
                                  const ImuStreams& imus,
                                  const rigspec::Rig& spec,
                                  const RunOptions& opt,
                                  const CalibrationError& cal_err,
                                  RunOutput* out) {
    const std::string ys = run_yaml(
        sc, imus.mti, imus.vn, out->stats, opt.calibration_errors, opt.sync_device_clocks, cal_err);
    out->files["run.yaml"].assign(ys.begin(), ys.end());
    const std::string rt = rigd_toml(spec, sc.seed, sc.suite, opt.sync_device_clocks);
    out->files["rigd.toml"].assign(rt.begin(), rt.end());
}

}  // namespace

RunOutput simulate_run(const Scenario& sc, const RunOptions& opt) {
    RunOutput out;
    auto t0 = Clock::now();
    ImuStreams imus(sc, opt);
    simulate_imus_and_truth(sc, &imus, &out);
    motion_and_imu_statistics(sc, imus, &out.stats);
    out.seconds_imu = since(t0);

    Rng lat(sc.seed, 21);
    simulate_serial(imus.o_mti, kMti30Serial, &lat, &out);
    simulate_serial(imus.o_vn, kVn100Serial, &lat, &out);

    t0 = Clock::now();
    simulate_rs16(sc, opt, &out);
    out.seconds_lidar = since(t0);

    write_scene(sc, &out);
    // What the log and rigd.toml say of the rig: the truth as its owner measured it.
    CalibrationError cal_err;
    if (opt.calibration_errors)
        cal_err = draw_calibration_error(opt.calibration, sc.seed, {"rs16", "mti30", "vn100"});
    const rigspec::Rig spec = as_measured(rig_spec(sc.rig, imus.s_mti, imus.s_vn), cal_err);
    write_run_yaml_and_rigd_toml(sc, imus, spec, opt, cal_err, &out);
    return out;
}

void write_run_folder(const std::string& dir,
                      const Scenario&,
                      const RunOptions& opt,
                      RunOutput& out) {
    const auto t0 = Clock::now();
    std::filesystem::create_directories(dir);
    for (const auto& [name, bytes] : out.files) {
        std::ofstream f(dir + "/" + name, std::ios::binary | std::ios::trunc);
        f.write(reinterpret_cast<const char*>(bytes.data()),
                static_cast<std::streamsize>(bytes.size()));
        if (!f) throw std::runtime_error("cannot write " + dir + "/" + name);
    }
    // run.lcm is what rigd makes of the captures: its replay (firmware/daemon/replay.hpp),
    // with the rigd.toml just written, so that every time in it is rigd's, never the truth.
    if (opt.lcm) {
        rigd::ReplayResult r;
        std::string error;
        if (!rigd::replay_run_folder(dir, dir + "/rigd.toml", dir + "/run.lcm", r, error))
            throw std::runtime_error("run.lcm: rigd's replay failed: " + error);
    }
    out.seconds_write = since(t0);
}

RunYaml read_run_yaml(const std::string& text) {
    RunYaml r;
    YAML::Node doc;
    try {
        doc = YAML::Load(text);
    } catch (const YAML::Exception& e) {
        throw std::runtime_error("run.yaml: " + e.msg);
    }
    if (!doc.IsMap()) return r;
    if (doc["suite"].IsScalar()) r.suite = doc["suite"].as<std::string>();
    const YAML::Node stats = doc["statistics"];
    if (!stats.IsMap()) return r;
    double v = 0.0;
    for (const auto& kv : stats)
        if (YAML::convert<double>::decode(kv.second, v))
            r.statistics[kv.first.as<std::string>()] = v;
    return r;
}

}  // namespace tumble::rigsim
