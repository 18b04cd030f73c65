// The rig and SAAVE parameters of a run: the log's calibration message, then the rig file's
// tables and [saave] of the config (docs/rig.md "The rig file"). Works on text; rigsaave's main
// reads the file.
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "config/reader.hpp"
#include "lcm/channels.hpp"
#include "rig/rig_file.hpp"
#include "rig/rig_lcm.hpp"
#include "rigsaave.hpp"

namespace tumble::rigsaave {

const char* lever_arm_source_name(LeverArmSource s) {
    switch (s) {
        case LeverArmSource::kCalibration: return "calibration";
        case LeverArmSource::kConfigCom: return "config com_rig_m";
        case LeverArmSource::kConfigLeverArm: return "config lever_arm_imu_m";
        case LeverArmSource::kPriorFile: return "--lever-arm-prior";
    }
    return "?";
}

namespace {

bool sets_any(const config::Document& doc, std::initializer_list<const char*> keys) {
    for (const char* k : keys)
        if (doc.values.count(k)) return true;
    return false;
}

config::Document parse_or_throw(const std::string& text, const std::string& file) {
    config::Document doc;
    if (text.empty()) return doc;
    if (auto err = config::parse(text, doc))
        throw ConfigError{{file + ":" + std::to_string(err->line) + ": " + err->message}};
    return doc;
}

}  // namespace

void read_lever_arm_prior(const std::string& path, Overrides& ov) {
    std::ifstream f(path);
    if (!f) throw std::runtime_error(path + ": cannot read");
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(f);
    } catch (const std::exception& e) {
        throw std::runtime_error(path + ": not JSON: " + e.what());
    }
    auto vec3 = [&](const char* key) {
        const auto it = j.find(key);
        if (it == j.end() || !it->is_array() || it->size() != 3)
            throw std::runtime_error(path + ": '" + key + "' is not an array of 3 numbers");
        Eigen::Vector3d v;
        for (int i = 0; i < 3; ++i) {
            const auto& x = (*it)[static_cast<std::size_t>(i)];
            if (!x.is_number())
                throw std::runtime_error(path + ": '" + key + "' is not an array of 3 numbers");
            v[i] = x.get<double>();
        }
        return v;
    };
    ov.lever_arm_imu_m = vec3("lever_arm_m");
    const Eigen::Vector3d sd = vec3("lever_arm_sigma_m");
    if (!(sd.minCoeff() > 0.0) || !(sd.maxCoeff() < 1.0))
        throw std::runtime_error(path + ": 'lever_arm_sigma_m' must be in (0, 1) m");
    ov.lever_arm_sigma_m = sd.maxCoeff();
}

Setup make_setup(const rig::calibration_t* calibration,
                 const std::string& config_text,
                 const std::string& file,
                 const Overrides& overrides) {
    Setup s;
    // The log's rig, or an empty one that only the config's tables fill.
    rigspec::Rig rig;
    if (calibration != nullptr) {
        for (const std::string& p : rigspec::from_message(*calibration, rig))
            s.warnings.push_back("calibration: " + p);
    }
    const config::Document doc = parse_or_throw(config_text, file);
    config::Reader r(doc, file);
    rigspec::read_rig(r, rig);
    if (overrides.com_rig_m) rig.com_rig_m = *overrides.com_rig_m;
    s.params = rigspec::saave_params_from_rig(rig);
    bool lever_from_config = false;
    rigspec::read_saave(r, s.params, &lever_from_config);
    if (overrides.lever_arm_mode) s.params.lever_arm_mode = *overrides.lever_arm_mode;
    if (overrides.lever_arm_imu_m) {
        const Eigen::Vector3d& t = *overrides.lever_arm_imu_m;
        s.params.imu.lever_arm_imu_m = {t.x(), t.y(), t.z()};
        lever_from_config = true;
    }
    if (overrides.lever_arm_sigma_m) s.params.imu.lever_arm_sigma_m = *overrides.lever_arm_sigma_m;
    r.check_unknown();
    if (!r.errors().empty()) throw ConfigError{r.errors()};
    if (lever_from_config)
        s.lever_arm_source = LeverArmSource::kConfigLeverArm;
    else if (overrides.com_rig_m ||
             sets_any(doc, {"rig.com_rig_m", "rig.mti30.p_rig_m", "rig.mti30.q_rig_wxyz"}))
        s.lever_arm_source = LeverArmSource::kConfigCom;
    if (overrides.lever_arm_imu_m) s.lever_arm_source = LeverArmSource::kPriorFile;
    if (!lever_from_config && !rig.lever_arm_imu_m("mti30")) {
        if (calibration == nullptr)
            throw ConfigError{{"no calibration message (" + std::string(channels::kCalibration) +
                               ") in the log and no MTi-30 lever arm in a config file: give "
                               "--config with [saave] lever_arm_imu_m, or [rig] com_rig_m and "
                               "[rig.mti30] p_rig_m"}};
        throw ConfigError{
            {"the calibration message has no 'mti30' sensor pose: give --config "
             "with [saave] lever_arm_imu_m or [rig.mti30] p_rig_m"}};
    }
    if (calibration != nullptr || rig.sensor("mti30") != nullptr) s.rig = std::move(rig);
    return s;
}

}  // namespace tumble::rigsaave
