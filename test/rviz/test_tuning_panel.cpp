// The tuning panel (rviz/tuning_panel.cpp) against the running stations (sim.launch, real time),
// driven as a person uses it, off-screen: it shows the avatar arm's stiffness in force (2000
// N/m), a stiffness typed and applied reaches the controller (its diagnostics' applied stiffness
// approaches it), and a value the operator arm's controller refuses (the observer's lower clamp
// above its upper one) is reported naming it, the field back at the value in force.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include <QApplication>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QPushButton>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <ros/ros.h>

#include "avatar_telemanip/rviz/tuning_panel.h"

namespace {

using avatar_telemanip::rviz_plugins::TuningPanel;

/// Spins ROS and Qt (as rviz does on its main loop) until done() or timeout_s pass.
bool spinUntil(const std::function<bool()>& done, double timeout_s) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline || !ros::ok())
      return false;
    ros::spinOnce();
    QApplication::processEvents();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

int armIndex(const std::string& arm) {
  for (std::size_t i = 0; i < TuningPanel::arms().size(); ++i)
    if (TuningPanel::arms()[i] == arm)
      return static_cast<int>(i);
  return -1;
}

TEST(TuningPanel, AStiffnessAppliedThroughThePanelReachesTheControllerAndARefusalIsReported) {
  ros::NodeHandle nh;
  std::atomic<double> applied_stiffness{-1.0};
  ros::Subscriber diagnostics = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 50, [&](const diagnostic_msgs::DiagnosticArray::ConstPtr& msg) {
        for (const auto& s : msg->status)
          if (s.name.size() >= 16 && s.name.compare(s.name.size() - 16, 16, "avatar right arm") == 0)
            for (const auto& kv : s.values)
              if (kv.key == "translational stiffness [N/m]")
                applied_stiffness = std::stod(kv.value);
      });

  TuningPanel panel;
  panel.show();
  auto* arm = panel.findChild<QComboBox*>("arm");
  auto* apply = panel.findChild<QPushButton*>("apply");
  auto* result = panel.findChild<QLabel*>("result");
  ASSERT_NE(arm, nullptr);
  ASSERT_NE(apply, nullptr);
  ASSERT_NE(result, nullptr);

  // The avatar's right arm: the value in force, then a new one applied.
  arm->setCurrentIndex(armIndex("/avatar/right_arm"));
  auto* stiffness = panel.findChild<QDoubleSpinBox*>("translational_stiffness");
  ASSERT_NE(stiffness, nullptr);
  ASSERT_TRUE(spinUntil([&] { return stiffness->isEnabled(); }, 90.0))
      << "no configuration from /avatar/right_arm: " << result->text().toStdString();
  EXPECT_DOUBLE_EQ(stiffness->value(), 2000.0);
  ASSERT_TRUE(spinUntil([&] { return applied_stiffness > 1900.0; }, 30.0))
      << "the arm's diagnostics: " << applied_stiffness;
  stiffness->setValue(1200.0);
  apply->click();
  EXPECT_NE(result->text().toStdString().find("applied: translational_stiffness = 1200"),
            std::string::npos)
      << result->text().toStdString();
  EXPECT_TRUE(spinUntil([&] { return applied_stiffness < 1300.0; }, 30.0))
      << "the controller's applied stiffness stays at " << applied_stiffness;
  std::printf("FIGURE: stiffness applied through the panel: the controller at %.0f N/m\n",
              applied_stiffness.load());

  // The operator's left arm refuses an observer whose lower clamp is above its upper one.
  arm->setCurrentIndex(armIndex("/operator/left_arm"));
  auto* observer_min = panel.findChild<QDoubleSpinBox*>("observer_min");
  ASSERT_NE(observer_min, nullptr);
  ASSERT_TRUE(spinUntil([&] { return observer_min->isEnabled(); }, 60.0))
      << "no configuration from /operator/left_arm: " << result->text().toStdString();
  const double in_force = observer_min->value();
  EXPECT_DOUBLE_EQ(in_force, 163.0);
  observer_min->setValue(600.0);  // above observer_max (500)
  apply->click();
  const std::string text = result->text().toStdString();
  EXPECT_NE(text.find("refused by the controller: observer_min = 600 refused (in force: 163)"),
            std::string::npos)
      << text;
  EXPECT_DOUBLE_EQ(observer_min->value(), in_force);
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "test_tuning_panel");
  qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
