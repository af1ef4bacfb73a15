// The 1 kHz path of the whole system allocates nothing after start-up: a malloc counter
// (test/control/allocation_counter.h) around TeleopSystem::stepControllers() — the four arm
// controllers, the F/T tares and corrections, the links and the avatar and operator hand
// controllers — over 10 s of simulated time of the harsh vase placement with a link cut, so the
// counted ticks cover the avatar's fade-in, following, a hold on command loss and the fade back
// in (the hands' comm-loss hold with it). The plants (stepPlants(): Simbody with its contact
// tracker) are outside the counted windows; their allocations are printed for scale.
#include <gtest/gtest.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "../control/allocation_counter.h"
#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/system/teleop_system.h"

namespace avatar_telemanip {
namespace system {
namespace {

const std::string kSource = AVATAR_TELEMANIP_SOURCE_DIR;
const std::string kUrdf = AVATAR_TELEMANIP_URDF_DIR;

constexpr std::int64_t kCountedTicks = 10000;  // 10 s of simulated time
constexpr double kScenarioStartS = 3.5;        // tare 0.2 s + fade 3 s + margin
constexpr std::int64_t kCutAfterStartTicks = 8000;
constexpr std::int64_t kCutTicks = 300;

std::vector<double>* g_sink = nullptr;  // keeps the self-check's allocation observable

TEST(RealtimeAllocations, TheCounterSeesAHeapAllocation) {
  test::AllocationCounter counter;
  g_sink = new std::vector<double>(64, 1.0);
  EXPECT_GE(counter.count(), 2);  // the vector object and its buffer
  delete g_sink;
  g_sink = nullptr;
}

TEST(RealtimeAllocations, ControllersLinksAndHandsAllocateNothingOver10sAfterStartUp) {
  const plant::Scenario vase =
      plant::Scenario::fromFile(kSource + "/config/scenarios/vase_place_harsh.yaml");
  TeleopSystemConfig config;
  config.source_dir = kSource;
  config.urdf_dir = kUrdf;
  config.delay_operator_to_avatar_ticks = 1;
  config.delay_avatar_to_operator_ticks = 1;
  // Start-up: the four arms tare over ft_tare_samples at 500 Hz (two ticks of the 1 kHz loop
  // per sample); counting starts 10 ticks after that, and the cut lies inside the window.
  config.ft_tare_samples = 100;
  const std::int64_t start_tick = 2 * *config.ft_tare_samples + 10;
  const std::int64_t cut_start = start_tick + kCutAfterStartTicks;
  config.link_cuts = {{cut_start, cut_start + kCutTicks}};
  TeleopSystem s(config, &vase);
  s.setScenario(&vase, kScenarioStartS);

  while (s.tick() < start_tick)
    s.step();
  ASSERT_TRUE(s.running()) << "not past the start-up tare at tick " << s.tick();

  long controller_allocations = 0, plant_allocations = 0;
  std::int64_t first_allocating_tick = -1;
  std::int64_t following_ticks = 0, holding_ticks = 0, fading_ticks = 0;
  for (std::int64_t k = 0; k < kCountedTicks; ++k) {
    long n = 0;
    {
      test::AllocationCounter counter;
      s.stepControllers();
      n = counter.count();
    }
    if (n > 0 && first_allocating_tick < 0)
      first_allocating_tick = s.tick();
    controller_allocations += n;
    {
      test::AllocationCounter counter;
      s.stepPlants();
      plant_allocations += counter.count();
    }
    // Which paths the counted ticks went through (outside the counted windows).
    for (int i = 0; i < kNumSides; ++i) {
      const control::AvatarArmState state = s.avatarArm(static_cast<Side>(i)).state();
      following_ticks += state == control::AvatarArmState::kFollowing;
      holding_ticks += state == control::AvatarArmState::kHolding;
      fading_ticks += state == control::AvatarArmState::kFadingIn;
    }
  }
  std::cout << "FIGURE: " << kCountedTicks
            << " ticks (10 s simulated) after start-up: " << controller_allocations
            << " heap allocations in the controllers, links and hands (goal 0); plants "
            << plant_allocations << " (Simbody, not counted); arm-ticks following "
            << following_ticks << ", fading in " << fading_ticks << ", holding " << holding_ticks
            << std::endl;
  EXPECT_EQ(controller_allocations, 0) << "first at tick " << first_allocating_tick;
  // The counted window exercised the paths it claims to.
  EXPECT_GT(following_ticks, 0);
  EXPECT_GT(fading_ticks, 0);
  EXPECT_GT(holding_ticks, 0);
}

}  // namespace
}  // namespace system
}  // namespace avatar_telemanip
