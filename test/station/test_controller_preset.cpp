// The controller presets (config/controllers/): `paper` and `tuned` set the same keys of the arm
// stations' laws; each addition of config/controllers/additions.yaml, taken back alone to the
// paper's value, changes what `tuned` loads, and all of them together give `paper`; the preset is
// chosen by request, then by the station file, then `tuned`; a bad value in a preset is refused
// naming the file and the key.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "avatar_telemanip/station/avatar_arm_station.h"
#include "avatar_telemanip/station/controller_preset.h"
#include "avatar_telemanip/station/operator_arm_station.h"
#include "avatar_telemanip/station/yaml_parameter_source.h"

namespace avatar_telemanip {
namespace station {
namespace {

const std::string kSource = AVATAR_TELEMANIP_SOURCE_DIR;

/// Every field the law loaders set, in one vector.
struct Law {
  control::OperatorArmControllerParams op;
  control::AvatarArmParameters av;

  std::vector<double> fields() const {
    const control::ForceFeedbackParams& f = op.force_feedback;
    return {op.command_gain,
            op.command_force_deadband_n,
            op.command_torque_deadband_nm,
            op.max_command_force_n,
            op.max_command_torque_nm,
            op.avatar_alpha_scales_command ? 1.0 : 0.0,
            f.feedback_gain,
            f.torque_scale,
            f.sensor_cutoff_hz,
            f.max_force_n,
            f.max_torque_nm,
            f.diff_cutoff_hz,
            f.diff_deadband_n,
            op.avatar_model.limits.velocity_threshold_rad_per_s,
            av.velocity_feedforward,
            av.acceleration_feedforward,
            av.goal_extrapolation ? 1.0 : 0.0,
            av.sensor_inertia_compensation ? 1.0 : 0.0};
  }

  void load(const ParameterSource& preset) {
    loadOperatorArmLawParameters(*preset.section(kOperatorArmPresetSection), op);
    loadAvatarArmLawParameters(*preset.section(kAvatarArmPresetSection), av);
  }
};

YamlParameterSource presetFile(const std::string& name) {
  return YamlParameterSource::fromFile(controllerPresetPath(kSource, name));
}

TEST(ControllerPresets, TheTunedPresetIsTheControllersDefaults) {
  Law defaults;
  Law tuned = defaults;
  tuned.load(presetFile("tuned"));
  EXPECT_EQ(tuned.fields(), defaults.fields());
}

TEST(ControllerPresets, EachAdditionTakenBackAloneChangesTunedAndAllOfThemGivePaper) {
  const YAML::Node paper = YAML::LoadFile(controllerPresetPath(kSource, "paper"));
  const YAML::Node additions = YAML::LoadFile(kSource + "/config/controllers/additions.yaml");
  ASSERT_TRUE(additions.IsSequence());
  ASSERT_GE(additions.size(), 13u);
  Law paper_law;
  paper_law.load(presetFile("paper"));
  Law all_taken_back;
  all_taken_back.load(presetFile("tuned"));
  const Law tuned = all_taken_back;
  for (const YAML::Node& addition : additions) {
    const std::string name = addition["name"].as<std::string>();
    ASSERT_FALSE(addition["why"].as<std::string>().empty()) << name;
    // The addition's keys at the paper's values, as the ablation runs it.
    YAML::Node back(YAML::NodeType::Map);
    for (const char* section : {kOperatorArmPresetSection, kAvatarArmPresetSection}) {
      if (!addition[section])
        continue;
      for (const YAML::Node& key : addition[section]) {
        const std::string k = key.as<std::string>();
        ASSERT_TRUE(paper[section][k]) << name << ": paper.yaml has no " << section << "/" << k;
        back[section][k] = paper[section][k];
      }
    }
    const YamlParameterSource source =
        YamlParameterSource::fromString(YAML::Dump(back), "without " + name);
    Law without = tuned;
    without.load(source);
    EXPECT_NE(without.fields(), tuned.fields()) << name << " does not change tuned";
    all_taken_back.load(source);
  }
  EXPECT_EQ(all_taken_back.fields(), paper_law.fields())
      << "paper differs from tuned by more than the listed additions";
}

TEST(ControllerPresets, ThePaperPresetHasThePapersConstants) {
  Law law;
  law.load(presetFile("paper"));
  EXPECT_DOUBLE_EQ(law.op.command_gain, 1.0);                            // Eq. (2): J^T F
  EXPECT_DOUBLE_EQ(law.op.force_feedback.torque_scale, 1.0);             // Eq. (4)
  EXPECT_DOUBLE_EQ(law.op.force_feedback.sensor_cutoff_hz, 0.0);
  EXPECT_NEAR(law.op.avatar_model.limits.velocity_threshold_rad_per_s, 40.0 * M_PI / 180.0,
              1e-12);                                                    // Eq. (8): 40 deg/s
  EXPECT_DOUBLE_EQ(law.av.velocity_feedforward, 0.0);                    // Eq. (10)
  EXPECT_DOUBLE_EQ(law.av.acceleration_feedforward, 0.0);
  EXPECT_FALSE(law.av.goal_extrapolation);
}

TEST(ControllerPresets, TheRequestWinsThenTheStationFileThenTuned) {
  const YamlParameterSource with = YamlParameterSource::fromString("controller: paper\n", "s.yaml");
  const YamlParameterSource without = YamlParameterSource::fromString("station: avatar\n", "s.yaml");
  EXPECT_EQ(controllerPresetName("tuned", with), "tuned");
  EXPECT_EQ(controllerPresetName("", with), "paper");
  EXPECT_EQ(controllerPresetName("", without), "tuned");
  EXPECT_EQ(controllerPresetPath("/src", "paper"), "/src/config/controllers/paper.yaml");
  EXPECT_EQ(controllerPresetPath("/src", "/tmp/x.yaml"), "/tmp/x.yaml");
  for (const char* station : {"avatar", "operator"}) {
    const YamlParameterSource file =
        YamlParameterSource::fromFile(kSource + "/config/stations/" + station + ".yaml");
    EXPECT_EQ(controllerPresetName("", file), "tuned") << station;
  }
}

TEST(ControllerPresets, ABadNameOrValueIsRefusedNamingIt) {
  const YamlParameterSource none = YamlParameterSource::fromString("{}", "s.yaml");
  try {
    controllerPresetName("Paper Law", none);
    FAIL() << "accepted";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'Paper Law'"), std::string::npos) << e.what();
  }
  const YamlParameterSource bad = YamlParameterSource::fromString(
      "operator_arm:\n  command_gain: 12.0\n", "bad_preset.yaml");
  Law law;
  try {
    law.load(bad);
    FAIL() << "accepted";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_preset.yaml: operator_arm/command_gain"),
              std::string::npos)
        << e.what();
  }
  EXPECT_DOUBLE_EQ(law.op.command_gain, control::OperatorArmControllerParams{}.command_gain);
}

}  // namespace
}  // namespace station
}  // namespace avatar_telemanip
