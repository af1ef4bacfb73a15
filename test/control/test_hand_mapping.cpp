// Glove-to-hand mapping, calibration, finger brakes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "allocation_counter.h"
#include "avatar_telemanip/control/finger_brake.h"
#include "avatar_telemanip/control/hand_mapping.h"
#include "hand_mappings.h"

namespace avatar_telemanip {
namespace control {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// An operator's calibration poses [rad]: the open hand does not read exactly 0 on a real glove.
HandCalibration openHand() {
  HandCalibration c;
  for (int i = 0; i < kGloveJoints; ++i)
    c.glove_rad[i] = 0.02 * (i % 3) - 0.01;
  for (int f = 1; f < kGloveFingers; ++f)
    c.glove_rad[gloveIndex(f, 0)] = 0.3;  // spread
  c.glove_rad[gloveIndex(0, 0)] = 0.1;    // thumb beside the index
  return c;
}
HandCalibration fist() {
  HandCalibration c;
  for (int f = 0; f < kGloveFingers; ++f) {
    c.glove_rad[gloveIndex(f, 0)] = 0.02;
    c.glove_rad[gloveIndex(f, 1)] = 1.3;
    c.glove_rad[gloveIndex(f, 2)] = 1.6;
    c.glove_rad[gloveIndex(f, 3)] = 1.0;
  }
  c.glove_rad[gloveIndex(0, 0)] = 0.4;
  return c;
}
HandCalibration thumbOpposed() {
  HandCalibration c = openHand();
  c.glove_rad[gloveIndex(0, 0)] = 1.1;
  return c;
}

Eigen::VectorXd mapOrDie(const HandMapping& mapping, const GloveVector& glove) {
  Eigen::VectorXd targets = Eigen::VectorXd::Zero(mapping.channels());
  EXPECT_EQ(mapping.map(glove, targets), MapStatus::kOk);
  return targets;
}

TEST(HandMapping, TheDescriptionsGiveTheAgreedChannelNamesAndValidGloveJoints) {
  const HandMapping svh = svhMapping();
  const HandMapping sih = sihMapping();
  ASSERT_EQ(svh.channels(), 9);
  ASSERT_EQ(sih.channels(), 5);
  const std::vector<std::string> svh_names = {
      "thumb_flexion", "thumb_opposition", "index_distal", "index_proximal", "middle_distal",
      "middle_proximal", "ring", "pinky", "finger_spread"};
  const std::vector<std::string> sih_names = {"thumb_flexion", "thumb_opposition", "index",
                                              "middle", "ring_pinky"};
  for (int i = 0; i < 9; ++i)
    EXPECT_EQ(svh.channel(i).name, svh_names[static_cast<std::size_t>(i)]);
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(sih.channel(i).name, sih_names[static_cast<std::size_t>(i)]);
  EXPECT_EQ(svh.channelIndex("index_proximal"), 3);
  EXPECT_EQ(sih.channelIndex("ring_pinky"), 4);
  EXPECT_EQ(svh.channelIndex("no_such_joint"), -1);
  // Each finger's channels read that finger's glove joints.
  EXPECT_EQ(svh.channel(svh.channelIndex("middle_proximal")).glove_index, gloveIndex(2, 1));
  EXPECT_EQ(svh.channel(svh.channelIndex("thumb_opposition")).glove_index, gloveIndex(0, 0));
  EXPECT_EQ(svh.channel(svh.channelIndex("finger_spread")).finger, -1);
  EXPECT_EQ(sih.channel(4).extra_brake_fingers, std::vector<int>{4});
}

TEST(HandMapping, EachChannelFollowsItsGloveJointWithinItsLimits) {
  for (const HandMapping& mapping : {svhMapping(), sihMapping()}) {
    for (int c = 0; c < mapping.channels(); ++c) {
      const HandChannel& ch = mapping.channel(c);
      GloveVector glove = GloveVector::Zero();
      Eigen::VectorXd previous = mapOrDie(mapping, glove);
      EXPECT_NEAR(previous[c], std::clamp(ch.offset, ch.lower_rad, ch.upper_rad), 1e-12);
      // Sweep the channel's own glove joint: its target follows linearly, monotonic, clamped;
      // other channels whose inputs do not include that joint do not move.
      for (double u = 0.05; u <= 10.0; u += 0.05) {
        glove[ch.glove_index] = u;
        const Eigen::VectorXd targets = mapOrDie(mapping, glove);
        const double expected = std::clamp(ch.offset + ch.gain * u, ch.lower_rad, ch.upper_rad);
        ASSERT_NEAR(targets[c], expected, 1e-12) << ch.name << " u=" << u;
        ASSERT_GE(targets[c], previous[c] - 1e-15) << ch.name;
        for (int o = 0; o < mapping.channels(); ++o) {
          ASSERT_GE(targets[o], mapping.channel(o).lower_rad);
          ASSERT_LE(targets[o], mapping.channel(o).upper_rad);
          bool reads = mapping.channel(o).glove_index == ch.glove_index;
          for (const auto& term : mapping.channel(o).extra_glove_terms) {
            reads = reads || term.first == ch.glove_index;
          }
          if (!reads) {
            ASSERT_EQ(targets[o], previous[o]) << mapping.channel(o).name;
          }
        }
        previous = targets;
      }
      EXPECT_EQ(previous[c], ch.upper_rad) << ch.name;  // saturates at the upper limit
    }
  }
}

TEST(HandMapping, CalibratedFistClosesAndOpenHandOpensEveryChannel) {
  for (HandMapping mapping : {svhMapping(), sihMapping()}) {
    mapping.calibrate(openHand(), fist(), thumbOpposed());
    const Eigen::VectorXd open = mapOrDie(mapping, openHand().glove_rad);
    const Eigen::VectorXd closed = mapOrDie(mapping, fist().glove_rad);
    const Eigen::VectorXd opposed = mapOrDie(mapping, thumbOpposed().glove_rad);
    for (int c = 0; c < mapping.channels(); ++c) {
      const HandChannel& ch = mapping.channel(c);
      const Eigen::VectorXd& at_lower = ch.lower_pose == HandPose::kFist ? closed : open;
      const Eigen::VectorXd& at_upper = ch.upper_pose == HandPose::kThumbOpposed ? opposed
                                        : ch.upper_pose == HandPose::kOpen       ? open
                                                                                 : closed;
      EXPECT_NEAR(at_lower[c], ch.lower_rad, 1e-12) << ch.name;
      EXPECT_NEAR(at_upper[c], ch.upper_rad, 1e-12) << ch.name;
    }
    // Flexion channels: the fist closes them fully, the open hand opens them fully.
    for (const char* name : {"index_proximal", "index_distal", "ring", "pinky", "index",
                             "ring_pinky", "thumb_flexion"}) {
      const int c = mapping.channelIndex(name);
      if (c < 0)
        continue;
      EXPECT_NEAR(closed[c], mapping.channel(c).upper_rad, 1e-12) << name;
      EXPECT_NEAR(open[c], mapping.channel(c).lower_rad, 1e-12) << name;
      EXPECT_GT(mapping.channel(c).upper_rad, mapping.channel(c).lower_rad + 0.5) << name;
    }
    // Halfway between open hand and fist: halfway closed (the mapping is linear).
    const GloveVector half = 0.5 * (openHand().glove_rad + fist().glove_rad);
    const int index = mapping.channelIndex(mapping.channels() == 9 ? "index_proximal" : "index");
    EXPECT_NEAR(mapOrDie(mapping, half)[index], 0.5 * mapping.channel(index).upper_rad, 1e-12);
  }
}

TEST(HandMapping, SvhFingerSpreadOpensWithTheOpenHand) {
  HandMapping svh = svhMapping();
  svh.calibrate(openHand(), fist(), thumbOpposed());
  const int spread = svh.channelIndex("finger_spread");
  EXPECT_EQ(mapOrDie(svh, openHand().glove_rad)[spread], svh.channel(spread).upper_rad);
  EXPECT_EQ(mapOrDie(svh, fist().glove_rad)[spread], 0.0);
}

TEST(HandMapping, BadGloveInputLeavesTheTargetsUntouched) {
  const HandMapping svh = svhMapping();
  Eigen::VectorXd targets = Eigen::VectorXd::Constant(9, 0.123);
  GloveVector glove = fist().glove_rad;
  glove[7] = kNaN;
  EXPECT_EQ(svh.map(glove, targets), MapStatus::kNonFinite);
  EXPECT_EQ(targets, Eigen::VectorXd::Constant(9, 0.123));
  glove[7] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(svh.map(glove, targets), MapStatus::kNonFinite);
  const Eigen::VectorXd short_glove = Eigen::VectorXd::Constant(16, 0.5);
  EXPECT_EQ(svh.map(short_glove, targets), MapStatus::kWrongSize);
  Eigen::VectorXd wrong_targets = Eigen::VectorXd::Constant(5, 0.7);
  EXPECT_EQ(svh.map(fist().glove_rad, wrong_targets), MapStatus::kWrongTargetSize);
  EXPECT_EQ(targets, Eigen::VectorXd::Constant(9, 0.123));
  EXPECT_EQ(wrong_targets, Eigen::VectorXd::Constant(5, 0.7));
  EXPECT_STREQ(toString(MapStatus::kNonFinite), "non-finite value");
}

TEST(HandMapping, MapAllocatesNothing) {
  const HandMapping svh = svhMapping();
  Eigen::Matrix<double, 9, 1> targets;
  const GloveVector glove = fist().glove_rad;
  test::AllocationCounter counter;
  for (int n = 0; n < 1000; ++n)
    svh.map(glove, targets);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_GT(targets.sum(), 0.0);
}

TEST(HandMapping, InvalidChannelsThrowNamingTheChannel) {
  auto message = [](std::vector<HandChannel> channels) {
    try {
      HandMapping mapping(std::move(channels));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::vector<HandChannel> channels = sihMapping().channelList();
  channels[2].glove_index = 20;
  EXPECT_NE(message(channels).find("channel 'index': glove_index = 20"), std::string::npos);
  channels = sihMapping().channelList();
  channels[3].upper_rad = channels[3].lower_rad;
  EXPECT_NE(message(channels).find("channel 'middle': limits"), std::string::npos);
  channels = sihMapping().channelList();
  channels[1].name = "thumb_flexion";
  EXPECT_NE(message(channels).find("'thumb_flexion': name used by more"), std::string::npos);
  channels = sihMapping().channelList();
  channels[4].extra_glove_terms.emplace_back(-1, 1.0);
  EXPECT_NE(message(channels).find("'ring_pinky': extra glove index -1"), std::string::npos);
  channels = sihMapping().channelList();
  channels[0].finger = 5;
  EXPECT_NE(message(channels).find("'thumb_flexion': finger = 5"), std::string::npos);
  channels = sihMapping().channelList();
  channels[0].gain = kNaN;
  EXPECT_NE(message(channels).find("gain"), std::string::npos);
}

TEST(HandMapping, CalibrationRefusesAJointThatDidNotMoveAndChangesNothing) {
  HandMapping svh = svhMapping();
  HandCalibration lazy_fist = fist();
  lazy_fist.glove_rad[gloveIndex(3, 1)] = openHand().glove_rad[gloveIndex(3, 1)];
  lazy_fist.glove_rad[gloveIndex(3, 2)] = openHand().glove_rad[gloveIndex(3, 2)];
  lazy_fist.glove_rad[gloveIndex(3, 3)] = openHand().glove_rad[gloveIndex(3, 3)];
  const double gain_before = svh.channel(0).gain;
  try {
    svh.calibrate(openHand(), lazy_fist, thumbOpposed());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("channel 'ring'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(svh.channel(0).gain, gain_before);  // thumb_flexion was fine, still not applied
  HandCalibration broken = fist();
  broken.glove_rad[gloveIndex(1, 2)] = kNaN;
  try {
    svh.calibrate(openHand(), broken, thumbOpposed());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fist pose has a non-finite reading at glove index 6"),
              std::string::npos)
        << e.what();
  }
}

TEST(FingerBrake, EngagesAboveOnReleasesBelowOffAndHoldsBetween) {
  FingerBrake brake(0.5, 0.3);  // [A]
  EXPECT_FALSE(brake.update(0.4));
  EXPECT_FALSE(brake.update(0.5));  // at the threshold: not above
  EXPECT_TRUE(brake.update(0.51));
  EXPECT_TRUE(brake.update(0.4));  // hysteresis band: stays on
  EXPECT_TRUE(brake.update(0.3));
  EXPECT_FALSE(brake.update(0.29));
  EXPECT_FALSE(brake.update(0.45));  // stays off in the band
  EXPECT_TRUE(brake.update(0.8));
  EXPECT_TRUE(brake.update(kNaN));  // bad sample: held
  EXPECT_EQ(brake.rejectedSamples(), 1u);
  brake.release();
  EXPECT_FALSE(brake.engaged());
  EXPECT_THROW(FingerBrake(0.3, 0.5), std::invalid_argument);
}

TEST(HandBrakes, EachFingerFollowsTheLargestCurrentOfItsChannels) {
  const HandMapping svh = svhMapping();
  HandBrakes brakes(svh, 0.5, 0.3);
  Eigen::VectorXd currents = Eigen::VectorXd::Zero(9);
  currents[svh.channelIndex("index_distal")] = 0.7;      // index presses on the object
  currents[svh.channelIndex("middle_proximal")] = -0.6;  // sign does not matter
  currents[svh.channelIndex("finger_spread")] = 2.0;     // no finger: no brake
  EXPECT_EQ(brakes.update(currents), MapStatus::kOk);
  EXPECT_EQ(brakes.engagedMask(), 0b00110u);
  EXPECT_NEAR(brakes.fingerCurrentsA()[2], 0.6, 1e-12);
  // The index current falls into the band (held), the middle below off (released).
  currents[svh.channelIndex("index_distal")] = 0.4;
  currents[svh.channelIndex("middle_proximal")] = 0.1;
  brakes.update(currents);
  EXPECT_EQ(brakes.engagedMask(), 0b00010u);
  // Bad input: brakes hold.
  Eigen::VectorXd bad = currents;
  bad[0] = kNaN;
  EXPECT_EQ(brakes.update(bad), MapStatus::kNonFinite);
  EXPECT_EQ(brakes.update(Eigen::VectorXd::Zero(5)), MapStatus::kWrongSize);
  EXPECT_EQ(brakes.engagedMask(), 0b00010u);
  // Communication loss releases everything.
  brakes.releaseAll();
  EXPECT_EQ(brakes.engagedMask(), 0u);
}

TEST(HandBrakes, SihRingPinkyChannelBrakesBothFingersAndThresholdsArePerFinger) {
  const HandMapping sih = sihMapping();
  HandBrakes brakes(sih, 1.0, 0.6);
  brakes.setThresholds(0, 2.0, 1.5);  // the thumb motor is stronger
  Eigen::VectorXd currents = Eigen::VectorXd::Zero(5);
  currents[sih.channelIndex("ring_pinky")] = 1.2;
  currents[sih.channelIndex("thumb_flexion")] = 1.2;
  brakes.update(currents);
  EXPECT_EQ(brakes.engagedMask(), 0b11000u);
  EXPECT_THROW(brakes.setThresholds(5, 1.0, 0.5), std::invalid_argument);
  // An explicit channel -> finger map works the same way.
  HandBrakes explicit_map(std::vector<int>{0, 0, 1, 2, 3}, 1.0, 0.6);
  explicit_map.update(currents);
  EXPECT_EQ(explicit_map.engagedMask(), 0b01001u);
  EXPECT_THROW(HandBrakes(std::vector<int>{0, 7}, 1.0, 0.6), std::invalid_argument);
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
