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

}  // namespace
}  // namespace system
}  // namespace avatar_telemanip
