// The shared parameter checks: each message wording to the letter (the parameter structs' tests
// and users match them), no allocation while the checks pass (a retuning validates on the
// controller's thread), and the enum-name lookup's answer for a value its table does not list.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "allocation_counter.h"
#include "avatar_telemanip/control/force_feedback.h"
#include "avatar_telemanip/control/oscillation_observer.h"
#include "avatar_telemanip/control/parameter_checks.h"
#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace control {
namespace {

template <typename F>
std::string messageOf(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(ParameterChecks, MessagesKeepTheirWording) {
  EXPECT_EQ(messageOf([] { require(false, "Owner", "gain", "in [0, 10]"); }),
            "Owner.gain must be in [0, 10]");
  EXPECT_EQ(messageOf([] { invalidValue("Owner", "period_s", 0.25, "finite and > 0 [s]"); }),
            "Owner: period_s = 0.25 must be finite and > 0 [s]");
  EXPECT_EQ(messageOf([] { invalidValue("Owner", "dft_size", 1000000, "in [16, 65536]"); }),
            "Owner: dft_size = 1e+06 must be in [16, 65536]");
  EXPECT_EQ(messageOf([] { valueNotIn("Owner", "timeout_s", 20.0, "(0, 10] s"); }),
            "Owner: timeout_s = 20.000000 must lie in (0, 10] s");
  EXPECT_EQ(messageOf([] { valueOutside("max_age_s", -1.0, "(0, 10] s"); }),
            "max_age_s = -1.000000 is outside (0, 10] s");
  EXPECT_EQ(messageOf([] { require(true, "Owner", "gain", "in [0, 10]"); }), "(no exception)");
}

TEST(ParameterChecks, FiniteRanges) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(finiteIn(0.0, 0.0, 1.0));
  EXPECT_TRUE(finiteIn(1.0, 0.0, 1.0));
  EXPECT_FALSE(finiteIn(1.5, 0.0, 1.0));
  EXPECT_FALSE(finiteIn(nan, 0.0, 1.0));
  EXPECT_FALSE(finiteIn(inf, 0.0, inf));
  EXPECT_TRUE(finitePositive(1e-300));
  EXPECT_FALSE(finitePositive(0.0));
  EXPECT_FALSE(finitePositive(nan));
  EXPECT_FALSE(finitePositive(inf));
}

TEST(ParameterChecks, PassingChecksDoNotAllocate) {
  const ForceFeedbackParams feedback;
  const OscillationObserverParams observer;
  test::AllocationCounter counter;
  require(finiteIn(0.5, 0.0, 1.0), "Owner", "gain", "in [0, 1]");
  feedback.validate();
  observer.validate();
  const ForceFeedbackParams& same = validated(feedback);
  const long allocations = counter.count();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(&same, &feedback);
}

enum class Colour : std::uint8_t { kRed, kGreen };

const char* nameOfColour(Colour c) {
  static constexpr EnumName<Colour> kNames[] = {{Colour::kRed, "red"}, {Colour::kGreen, "green"}};
  return nameOf(c, kNames);
}

TEST(EnumNames, ListedValuesHaveTheirNameOthersAreUnknown) {
  EXPECT_STREQ(nameOfColour(Colour::kRed), "red");
  EXPECT_STREQ(nameOfColour(Colour::kGreen), "green");
  EXPECT_STREQ(nameOfColour(static_cast<Colour>(7)), "unknown");
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
