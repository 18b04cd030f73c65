// The rig and SAAVE parameters of a run: the log's calibration message, then the rig file's
// tables and [saave] of the config (docs/rig.md "The rig file"). Works on text; rigsaave's main
// reads the file.
#include <cmath>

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
    r.check_unknown();
    if (!r.errors().empty()) throw ConfigError{r.errors()};
    if (lever_from_config)
        s.lever_arm_source = LeverArmSource::kConfigLeverArm;
    else if (overrides.com_rig_m ||
             sets_any(doc, {"rig.com_rig_m", "rig.mti30.p_rig_m", "rig.mti30.q_rig_wxyz"}))
        s.lever_arm_source = LeverArmSource::kConfigCom;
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
