// Where each joint_states entry comes from (station::JointStateMap): arm joints, finger channels
// and the mimic joints that follow them, from a small URDF and from the stations' own.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../plant/test_arm_model_urdfs.h"
#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/station/joint_state_map.h"

namespace avatar_telemanip {
namespace station {
namespace {

const std::string kSource = AVATAR_TELEMANIP_SOURCE_DIR;
const std::string kUrdf = AVATAR_TELEMANIP_URDF_DIR;
using Kind = JointSource::Kind;

/// A joint at the parent's origin, about z, with an optional <mimic> element.
std::string joint(const std::string& name,
                  const std::string& type,
                  const std::string& parent,
                  const std::string& child,
                  const std::string& mimic = "") {
  std::string xml = plant::test::jointXml(name, type, parent, child, "0 0 0", "0 0 0");
  return xml.insert(xml.size() - std::strlen("</joint>"), mimic);
}

std::string mimic(const std::string& followed, double multiplier, double offset) {
  return "<mimic joint=\"" + followed + "\" multiplier=\"" + std::to_string(multiplier) +
         "\" offset=\"" + std::to_string(offset) + "\"/>";
}

/// A station "s": the left arm with two of its joints, a fixed mount, the right hand's channel
/// "h/c0", a joint that follows it, one that follows the left arm's joint2, a joint nothing
/// drives and one that follows a joint that does not exist.
std::string smallStation() {
  std::string xml = "<robot name=\"s\">";
  for (const char* name : {"base", "l1", "l2", "mount", "c0", "c0f", "l2f", "free", "lost"})
    xml += "<link name=\"" + std::string(name) + "\"/>";
  xml += joint("s/left/joint1", "continuous", "base", "l1");
  xml += joint("s/left/joint2", "continuous", "l1", "l2");
  xml += joint("s/right/mount", "fixed", "base", "mount");
  xml += joint("s/right/h/c0", "continuous", "mount", "c0");
  xml += joint("s/right/h/c0_follower", "continuous", "c0", "c0f", mimic("s/right/h/c0", 0.5, 0.1));
  xml += joint("s/left/follows_joint2", "continuous", "l2", "l2f", mimic("s/left/joint2", -2, 0));
  xml += joint("s/right/free", "continuous", "base", "free");
  xml += joint("s/right/lost", "continuous", "base", "lost", mimic("s/right/nothing", 3, 1));
  return xml + "</robot>";
}

std::array<JointStateMap::Hand, plant::kNumSides> rightHand(const std::string& end_effector) {
  std::array<JointStateMap::Hand, plant::kNumSides> hands;
  hands[1].end_effector = end_effector;
  hands[1].channels = {"c0"};
  return hands;
}

/// The source of joint `name`: its kind, side, index and line (multiplier, offset [rad]).
void expectSource(const JointStateMap& map,
                  const std::string& name,
                  Kind kind,
                  int side = 0,
                  int index = 0,
                  double multiplier = 1.0,
                  double offset_rad = 0.0) {
  const auto it = std::find(map.names().begin(), map.names().end(), name);
  ASSERT_NE(it, map.names().end()) << "no joint " << name;
  const JointSource& src = map.sources()[static_cast<std::size_t>(it - map.names().begin())];
  EXPECT_EQ(src.kind, kind) << name;
  EXPECT_EQ(src.side, side) << name;
  EXPECT_EQ(src.index, index) << name;
  EXPECT_DOUBLE_EQ(src.multiplier, multiplier) << name;
  EXPECT_DOUBLE_EQ(src.offset_rad, offset_rad) << name;
}

TEST(JointStateMap, ArmJointsChannelsAndTheirMimicJointsAndNothingFixed) {
  const JointStateMap map(smallStation(), "s", rightHand("h"));
  ASSERT_EQ(map.names().size(), map.sources().size());
  EXPECT_EQ(map.names().size(), 7u);  // every joint but the fixed mount
  EXPECT_EQ(std::count(map.names().begin(), map.names().end(), "s/right/mount"), 0);
  expectSource(map, "s/left/joint1", Kind::kArm, 0, 0);
  expectSource(map, "s/left/joint2", Kind::kArm, 0, 1);
  expectSource(map, "s/right/h/c0", Kind::kFinger, 1, 0);
  expectSource(map, "s/right/h/c0_follower", Kind::kFinger, 1, 0, 0.5, 0.1);
  expectSource(map, "s/left/follows_joint2", Kind::kArm, 0, 1, -2.0, 0.0);
  expectSource(map, "s/right/free", Kind::kFixedZero);
  expectSource(map, "s/right/lost", Kind::kFixedZero);  // at 0, not at its offset
}

TEST(JointStateMap, AnotherStationPrefixOrHandNameFindsNoSource) {
  const JointStateMap map(smallStation(), "s", rightHand("other"));
  expectSource(map, "s/right/h/c0", Kind::kFixedZero);
  expectSource(map, "s/right/h/c0_follower", Kind::kFixedZero);
  expectSource(map, "s/left/joint1", Kind::kArm, 0, 0);
  const JointStateMap other(smallStation(), "t", rightHand("h"));
  expectSource(other, "s/left/joint1", Kind::kFixedZero);
}

TEST(JointStateMap, TextThatIsNotAUrdfIsRefused) {
  EXPECT_THROW(JointStateMap("<robot", "s", {}), std::invalid_argument);
}

class StationJointStates : public ::testing::TestWithParam<plant::StationKind> {};

TEST_P(StationJointStates, EveryMovableJointHasASourceAndReadsTheSimulatorsState) {
  const bool avatar = GetParam() == plant::StationKind::kAvatar;
  const std::string station = avatar ? "avatar" : "operator";
  const std::string path = kUrdf + "/" + station + ".urdf";
  const std::string xml = plant::test::readFile(path);
  ASSERT_FALSE(xml.empty()) << "missing " << path;
  plant::StationSimulatorConfig config =
      plant::StationSimulatorConfig::load(GetParam(), kSource, path);
  config.objects.clear();
  plant::StationSimulator simulator(config);
  const JointStateMap map(xml, station, JointStateMap::handsOf(simulator));
  int arm = 0, finger = 0, mimic = 0;
  for (std::size_t i = 0; i < map.sources().size(); ++i) {
    const JointSource& src = map.sources()[i];
    EXPECT_NE(src.kind, Kind::kFixedZero) << map.names()[i];
    arm += src.kind == Kind::kArm ? 1 : 0;
    finger += src.kind == Kind::kFinger ? 1 : 0;
    mimic += src.multiplier != 1.0 || src.offset_rad != 0.0 ? 1 : 0;
  }
  EXPECT_EQ(arm, 2 * kArmDof);
  std::size_t channels = 0;
  for (int s = 0; s < plant::kNumSides; ++s)
    channels += simulator.fingerChannelNames(static_cast<plant::Side>(s)).size();
  if (avatar) {
    EXPECT_GT(static_cast<std::size_t>(finger), channels);  // channels and their mimic joints
    EXPECT_GT(mimic, 0);
  } else {
    EXPECT_EQ(finger, 0);
  }

  // Close the hands half-way and let them move: each joint reads its source through its line.
  for (int s = 0; s < plant::kNumSides; ++s) {
    const plant::Side side = static_cast<plant::Side>(s);
    const std::size_t n = simulator.fingerChannelNames(side).size();
    if (n > 0) {
      ASSERT_TRUE(simulator.setFingerTargets(side, Eigen::VectorXd::Constant(n, 0.3)));
    }
  }
  for (int k = 0; k < 100; ++k)
    simulator.step();
  std::vector<double> position(map.names().size()), velocity(map.names().size());
  map.read(simulator, position.data(), velocity.data());
  bool a_finger_moved = false;
  for (std::size_t i = 0; i < map.sources().size(); ++i) {
    const JointSource& src = map.sources()[i];
    const plant::Side side = static_cast<plant::Side>(src.side);
    double q = 0.0, qd = 0.0;
    if (src.kind == Kind::kArm) {
      q = simulator.armState(side).q[src.index];
      qd = simulator.armState(side).qd[src.index];
    } else {
      q = simulator.fingerChannels(side)[static_cast<std::size_t>(src.index)].position_rad;
      qd = simulator.fingerChannels(side)[static_cast<std::size_t>(src.index)].velocity_rad_per_s;
      a_finger_moved = a_finger_moved || std::abs(q) > 0.01;
    }
    EXPECT_EQ(position[i], src.multiplier * q + src.offset_rad) << map.names()[i];
    EXPECT_EQ(velocity[i], src.multiplier * qd) << map.names()[i];
  }
  EXPECT_EQ(a_finger_moved, avatar);
}

INSTANTIATE_TEST_SUITE_P(BothStations,
                         StationJointStates,
                         ::testing::Values(plant::StationKind::kAvatar,
                                           plant::StationKind::kOperator));

}  // namespace
}  // namespace station
}  // namespace avatar_telemanip
