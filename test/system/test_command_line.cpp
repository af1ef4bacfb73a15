#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "avatar_telemanip/system/command_line.h"

namespace avatar_telemanip {
namespace system {
namespace {

std::string refusal(const std::string& flag, const std::string& text, double lo, double hi) {
  try {
    parseNumberArgument(flag, text, lo, hi);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(CommandLine, NumbersInTheirRangeAreTakenAndEverythingElseIsRefusedByName) {
  EXPECT_DOUBLE_EQ(parseNumberArgument("--delay-ms", "30", 0.0, 1000.0), 30.0);
  EXPECT_DOUBLE_EQ(parseNumberArgument("--sim-hours", "0.25", 1e-3, 1000.0), 0.25);
  EXPECT_DOUBLE_EQ(parseNumberArgument("--delay-ms", "1000", 0.0, 1000.0), 1000.0);  // bounds in
  for (const std::string bad : {"", "abc", "3x", "1e400", "nan", "inf", "-1", "1000.5"}) {
    const std::string what = refusal("--delay-ms", bad, 0.0, 1000.0);
    EXPECT_NE(what.find("--delay-ms '" + bad + "' must be a number in [0, 1000]"),
              std::string::npos)
        << "'" << bad << "': " << what;
  }
}

TEST(CommandLine, ListsDropEmptyNamesAndNeedOne) {
  EXPECT_EQ(parseListArgument("--scenarios", "puzzle,,waving,"),
            (std::vector<std::string>{"puzzle", "waving"}));
  EXPECT_EQ(parseListArgument("--scenarios", "free_motion"),
            (std::vector<std::string>{"free_motion"}));
  for (const std::string bad : {"", ",", ",,,"}) {
    try {
      parseListArgument("--scenarios", bad);
      ADD_FAILURE() << "'" << bad << "' was taken";
    } catch (const UsageError& e) {
      EXPECT_STREQ(e.what(), "--scenarios needs at least one name");
    }
  }
}

TEST(CommandLine, AnUnmodelledLoadIsAMassOrAMassAndItsPoint) {
  const auto mass_only = parseUnmodelledLoadArgument("--unmodelled-load", "0.15");
  EXPECT_DOUBLE_EQ(mass_only.mass_kg, 0.15);
  EXPECT_TRUE(mass_only.com_in_sensor_m.isApprox(Eigen::Vector3d(0.03, 0.0, 0.04)));
  const auto with_point = parseUnmodelledLoadArgument("--unmodelled-load", "0.2,0,0.01,0.1");
  EXPECT_DOUBLE_EQ(with_point.mass_kg, 0.2);
  EXPECT_TRUE(with_point.com_in_sensor_m.isApprox(Eigen::Vector3d(0.0, 0.01, 0.1)));
  for (const std::string bad : {"", "0.1,0", "-0.1", "6", "0.1,0,0,0.3", "0.1,a,0,0"}) {
    try {
      parseUnmodelledLoadArgument("--unmodelled-load", bad);
      ADD_FAILURE() << "'" << bad << "' was taken";
    } catch (const UsageError& e) {
      EXPECT_NE(std::string(e.what()).find("--unmodelled-load"), std::string::npos) << e.what();
    }
  }
}

TEST(CommandLine, TheWalkerGivesEachFlagItsValueAndNamesWhatIsWrong) {
  const char* argv[] = {"tool", "--out", "a.csv", "--delay-ms", "30", "--flag"};
  ArgumentWalker args(6, const_cast<char**>(argv));
  ASSERT_TRUE(args.next());
  EXPECT_TRUE(args.is("--out"));
  EXPECT_EQ(args.value(), "a.csv");
  ASSERT_TRUE(args.next());
  EXPECT_DOUBLE_EQ(args.number(0.0, 100.0), 30.0);
  ASSERT_TRUE(args.next());
  EXPECT_EQ(args.arg(), "--flag");
  try {
    args.value();
    ADD_FAILURE() << "a flag without its value was taken";
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "--flag needs a value");
  }
  try {
    args.unknown();
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "unknown argument '--flag'");
  }
  EXPECT_FALSE(args.next());
  const char* out_of_range[] = {"tool", "--delay-ms", "3000"};
  ArgumentWalker bad(3, const_cast<char**>(out_of_range));
  ASSERT_TRUE(bad.next());
  EXPECT_THROW(bad.number(0.0, 1000.0), UsageError);
}

}  // namespace
}  // namespace system
}  // namespace avatar_telemanip
