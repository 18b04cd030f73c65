// rigdecode xbus: one flat JSON line per Xbus frame (docs/protocols/xbus.md lists the keys).
#include <array>
#include <string>

#include "rigdecode.hpp"
#include "util/hex.hpp"
#include "xbus/mtdata2.hpp"
#include "xbus/xbus_framer.hpp"
#include "xbus/xbus_messages.hpp"

namespace tumble::rigdecode {

namespace {

using namespace tumble::xbus;

std::string_view frame_name(CoordFrame f) {
    switch (f) {
        case CoordFrame::kEnu: return "ENU";
        case CoordFrame::kNed: return "NED";
        case CoordFrame::kNwu: return "NWU";
    }
    return "?";
}

// The orientation and velocity groups carry a coordinate frame (docs/protocols/xbus.md §1.4).
bool has_frame(Field f) {
    return f == Field::kQuaternion || f == Field::kRotationMatrix || f == Field::kEulerAngles ||
           f == Field::kVelocityXyz;
}

struct Stats {
    uint64_t unknown_ids = 0;
    uint64_t mtdata2_errors = 0;
    uint64_t payload_errors = 0;  // a known configuration message with a malformed payload
    std::array<uint64_t, 256> per_mid{};
    std::array<size_t, 256> last_len{};  // for the Set/Req name of the per-MID count
};

void put_status_word(Json& j, uint32_t w) {
    const StatusFlags f = decode_status_word(w);
    j["status_word"] = w;
    j["accel_clip"] = json_array(std::span<const bool>(f.accel_clip));
    j["gyro_clip"] = json_array(std::span<const bool>(f.gyro_clip));
    j["mag_clip"] = json_array(std::span<const bool>(f.mag_clip));
    j["clipping"] = f.clipping;
}

void put_mtdata2(Json& j, std::span<const uint8_t> payload, Stats& st) {
    MtData2 m;
    size_t err_at = 0;
    const Mtdata2Status status = decode_mtdata2(payload, m, &err_at);
    for (const FieldInfo& fi : field_table()) {
        if (!m.has(fi.field)) continue;
        switch (fi.field) {
            case Field::kPacketCounter: j["packet_counter"] = uint32_t{m.packet_counter}; break;
            case Field::kSampleTimeFine: j["sample_time_fine"] = m.sample_time_fine; break;
            case Field::kSampleTimeCoarse: j["sample_time_coarse"] = m.sample_time_coarse; break;
            case Field::kUtcTime: {
                std::array<char, kUtcIsoBytes> buf{};
                j["utc_time"] = format_utc_iso(m.utc, buf);
                j["utc_flags"] = uint32_t{m.utc.flags};
                break;
            }
            case Field::kBaroPressure: j["baro_pressure_pa"] = m.baro_pressure_pa; break;
            case Field::kStatusByte: j["status_byte"] = uint32_t{m.status_byte}; break;
            case Field::kStatusWord: put_status_word(j, m.status_word); break;
            case Field::kGnssPvt: {
                const auto names = gnss_pvt_names();
                const auto values = gnss_pvt_values(m.gnss_pvt);
                std::string key;
                for (size_t k = 0; k < kGnssPvtFieldCount; ++k) {
                    key.assign("gnss_pvt_").append(names[k]);
                    j[key] = values[k];
                }
                break;
            }
            default: {
                // Real-valued: float32 values are printed widened to double, exactly.
                const RealField& rf = m.r(fi.field);
                if (fi.reals == 1)
                    j[std::string(fi.key)] = rf.v[0];
                else
                    j[std::string(fi.key)] =
                        json_array(std::span<const double>(rf.v.data(), fi.reals));
                if (has_frame(fi.field)) j[std::string(fi.key) + "_frame"] = frame_name(rf.frame);
                break;
            }
        }
    }
    if (m.unknown_ids) j["unknown_ids"] = uint32_t{m.unknown_ids};
    st.unknown_ids += m.unknown_ids;
    if (status != Mtdata2Status::kOk) {
        ++st.mtdata2_errors;
        j["error"] = to_string(status);
        j["error_offset"] = uint64_t{err_at};
    }
}

void put_output_config(Json& j, std::span<const uint8_t> payload, Stats& st) {
    OutputConfiguration cfg;
    if (!decode_output_configuration(payload, cfg)) {
        ++st.payload_errors;
        j["error"] = "bad_payload";
        return;
    }
    std::array<uint32_t, kMaxOutputConfigEntries> ids{}, rates{};
    for (size_t i = 0; i < cfg.count; ++i) {
        ids[i] = cfg.entries[i].data_id;
        rates[i] = cfg.entries[i].rate_hz;
    }
    j["data_ids"] = json_array(std::span<const uint32_t>(ids.data(), cfg.count));
    j["rates_hz"] = json_array(std::span<const uint32_t>(rates.data(), cfg.count));
}

void put_payload(Json& j, const FrameView& v, Stats& st) {
    switch (v.mid) {
        case mid::kMtData2: put_mtdata2(j, v.payload, st); return;
        case mid::kDeviceId: {
            uint64_t id = 0;
            if (decode_device_id(v.payload, id)) {
                j["device_id"] = id;
                j["device_id_hex"] = to_hex(v.payload);
            } else {
                ++st.payload_errors;
                j["error"] = "bad_payload";
            }
            return;
        }
        case mid::kSetBaudrate:
        case mid::kSetBaudrateAck: {
            if (v.payload.empty()) return;
            uint32_t bps = 0;
            if (decode_baudrate(v.payload, bps))
                j["baud_bps"] = bps;
            else
                j["baud_code"] = uint32_t{v.payload[0]};
            return;
        }
        case mid::kSetOutputConfiguration:
        case mid::kSetOutputConfigurationAck:
            if (!v.payload.empty()) put_output_config(j, v.payload, st);
            return;
        case mid::kError: {
            ErrorMessage e;
            if (decode_error(v.payload, e)) {
                j["error_code"] = uint32_t{e.code};
                j["error_name"] = error_name(e.code);
                if (!e.extra.empty()) j["error_extra_hex"] = to_hex(e.extra);
            } else {
                ++st.payload_errors;
                j["error"] = "bad_payload";
            }
            return;
        }
        default:
            if (!v.payload.empty()) j["payload_hex"] = to_hex(v.payload);
            return;
    }
}

void print_frame(const FrameView& v,
                 const std::optional<int64_t>& recv_ns,
                 std::FILE* out,
                 Stats& st) {
    Json j;
    j["mid"] = uint32_t{v.mid};
    j["message"] = message_name(v.mid, v.payload.size());
    // A frame is stamped with the chunk that completed it: when it became available.
    if (recv_ns) j["recv_ns"] = *recv_ns;
    j["bid"] = uint32_t{v.bid};
    j["length"] = uint64_t{v.payload.size()};
    put_payload(j, v, st);
    j["hex"] = to_hex(v.frame);
    ++st.per_mid[v.mid];
    st.last_len[v.mid] = v.payload.size();
    std::fputs(json_line(j).c_str(), out);
    std::fputc('\n', out);
}

}  // namespace

int decode_xbus(std::span<const SerialChunk> chunks, std::FILE* out, Json& summary) {
    Framer framer;
    Stats st;
    frame_chunks(framer, chunks, [&](const FrameView& v, std::optional<int64_t> recv_ns) {
        print_frame(v, recv_ns, out, st);
    });

    const FramerCounters& k = framer.counters();
    summary["frames"] = k.frames;
    put_candidate_errors(k, summary);
    summary["overflow_bytes"] = k.overflow_bytes;
    summary["truncated"] = k.truncated_at_end;
    summary["unknown_ids"] = st.unknown_ids;
    summary["mtdata2_errors"] = st.mtdata2_errors;
    summary["payload_errors"] = st.payload_errors;
    for (size_t m = 0; m < st.per_mid.size(); ++m) {
        if (!st.per_mid[m]) continue;
        const auto name = message_name(static_cast<uint8_t>(m), st.last_len[m]);
        summary["count_" + std::string(name == "Unknown" ? "mid_" + std::to_string(m) : name)] =
            st.per_mid[m];
    }
    return 0;
}

}  // namespace tumble::rigdecode
