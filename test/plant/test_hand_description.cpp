// The hand description files (plant::readHandDescription): both shipped hands read as the
// simulator and the glove mapping use them, and a bad file is refused naming the file, the
// channel and the key.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "avatar_telemanip/plant/hand_description.h"

namespace avatar_telemanip {
namespace plant {
namespace {

const std::string kHands = std::string(AVATAR_TELEMANIP_SOURCE_DIR) + "/config/hands/";

TEST(HandDescription, TheShippedHandsReadWithTheirChannelsAndGloveInputs) {
  const HandDescription svh = readHandDescription(kHands + "svh.yaml");
  const HandDescription sih = readHandDescription(kHands + "sih.yaml");
  EXPECT_EQ(svh.hand, "svh");
  ASSERT_EQ(svh.channels.size(), 9u);
  ASSERT_EQ(sih.channels.size(), 5u);
  const HandChannelDescription& spread = svh.channels.back();
  EXPECT_EQ(spread.name, "finger_spread");
  EXPECT_TRUE(spread.brake_fingers.empty());  // switches no brake
  EXPECT_EQ(spread.glove.readings, std::vector<int>{16});  // pinky abduction
  EXPECT_EQ(spread.glove.lower_pose, "fist");
  EXPECT_EQ(spread.glove.upper_pose, "open");
  const HandChannelDescription& ring_pinky = sih.channels.back();
  EXPECT_EQ(ring_pinky.name, "ring_pinky");
  EXPECT_EQ(ring_pinky.brake_fingers, (std::vector<int>{3, 4}));
  EXPECT_EQ(ring_pinky.glove.readings, (std::vector<int>{13, 14, 15, 17, 18, 19}));
  EXPECT_DOUBLE_EQ(ring_pinky.glove.range_rad, 8.4);
  EXPECT_EQ(ring_pinky.coupled.size(), 3u);
  for (const HandDescription* hand : {&svh, &sih}) {
    for (const HandChannelDescription& c : hand->channels) {
      EXPECT_LT(c.lower_rad, c.upper_rad) << c.name;
      EXPECT_FALSE(c.glove.readings.empty()) << c.name;
      EXPECT_GT(c.glove.range_rad, 0.0) << c.name;
    }
  }
}

/// The SVH file with one line replaced.
std::string variant(const std::string& from, const std::string& to) {
  std::ifstream in(kHands + "svh.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  const std::string path = ::testing::TempDir() + "/hand_description_variant.yaml";
  std::ofstream(path) << text;
  return path;
}

std::string refusal(const std::string& path) {
  try {
    readHandDescription(path);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(HandDescription, ABadFileIsRefusedNamingTheChannelAndKey) {
  struct Case {
    const char* from;
    const char* to;
    const char* names;
  };
  const Case cases[] = {
      {"glove: {readings: [index/1], range: 1.40}", "glove: {readings: [index/7], range: 1.40}",
       "channel 'index_proximal': glove: readings: 'index/7' is not a glove reading"},
      {"glove: {readings: [index/1], range: 1.40}", "glove: {readings: [indx/1], range: 1.40}",
       "channel 'index_proximal': glove: readings: 'indx/1'"},
      {"glove: {readings: [index/1], range: 1.40}", "glove: {readings: [index/1], range: 0.0}",
       "channel 'index_proximal': glove: range: must be positive"},
      {"glove: {readings: [index/1], range: 1.40}",
       "glove: {readings: [index/1], range: 1.40, upper_pose: claw}",
       "channel 'index_proximal': glove: upper_pose: 'claw' is not a calibration pose"},
      {"glove: {readings: [index/1], range: 1.40}", "nothing: 0",
       "channel 'index_proximal': glove: missing"},
      {"limits: [0.0, 0.798]", "limits: [0.798, 0.0]",
       "channel 'index_proximal': limits: lower is not below upper"},
      {"fingers: [index]\n    coupled: []", "fingers: [indexx]\n    coupled: []",
       "channel 'index_proximal': fingers: 'indexx' is not a finger"},
  };
  for (const Case& c : cases) {
    const std::string path = variant(c.from, c.to);
    const std::string what = refusal(path);
    EXPECT_NE(what.find(c.names), std::string::npos) << "refusal: '" << what << "'";
    EXPECT_NE(what.find(path), std::string::npos) << what;
  }
  EXPECT_NE(refusal(kHands + "no_such_hand.yaml").find("cannot be read"), std::string::npos);
}

}  // namespace
}  // namespace plant
}  // namespace avatar_telemanip
