// avatar_telemanip/TuningPanel: an rviz panel to tune the arms live while watching them.
//
// Per arm (/avatar/<side>_arm, /operator/<side>_arm, chosen in the panel): the values people
// tune, each bound to that arm nodelet's dynamic_reconfigure server (cfg/AvatarArm.cfg,
// cfg/OperatorArm.cfg) through dynamic_reconfigure::Client. The fields show the value in force
// (the server's reply, also after another client's change); "Apply" sends the edited ones, and a
// value the controller refuses (the server then keeps the configuration in force) is reported
// beside the button, naming it. Below, the arm's live status from /diagnostics (state, stop
// reason, beta, loop rate, sensor age, controller preset) and "Resume" (the avatar arm's ~resume:
// recovery after repeated contact stops). rqt_reconfigure, where installed, shows the same servers.
//
// Threading: ROS callbacks (the clients', /diagnostics) come on rviz's main loop, the panel's
// thread; the panel spins nothing itself.
#pragma once

#ifndef Q_MOC_RUN
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <dynamic_reconfigure/client.h>
#include <ros/ros.h>
#include <rviz/panel.h>

#include "avatar_telemanip/AvatarArmConfig.h"
#include "avatar_telemanip/OperatorArmConfig.h"
#endif

class QComboBox;
class QDoubleSpinBox;
class QFormLayout;
class QLabel;
class QPushButton;

namespace avatar_telemanip {
namespace rviz_plugins {

class TuningPanel : public rviz::Panel {
  Q_OBJECT

 public:
  explicit TuningPanel(QWidget* parent = nullptr);
  ~TuningPanel() override;

  void load(const rviz::Config& config) override;
  void save(rviz::Config config) const override;

  /// The arms the panel offers (their nodelets' namespaces).
  static const std::vector<std::string>& arms();

 public Q_SLOTS:
  void selectArm(int index);
  void apply();
  void resume();

 private:
  struct Field {
    std::string name;
    QDoubleSpinBox* box = nullptr;
    double in_force = 0.0;
    double shown = 0.0;  // in_force as the field shows it (rounded to its decimals)
    bool known = false;
  };
  void buildFields(bool avatar);
  void onAvatarConfig(const AvatarArmConfig& config);
  void onOperatorConfig(const OperatorArmConfig& config);
  void showInForce(const std::map<std::string, double>& values);
  void onDiagnostics(const diagnostic_msgs::DiagnosticArray::ConstPtr& msg);
  void reportRefusals();

  ros::NodeHandle nh_;
  ros::Subscriber diagnostics_sub_;
  std::unique_ptr<dynamic_reconfigure::Client<AvatarArmConfig>> avatar_client_;
  std::unique_ptr<dynamic_reconfigure::Client<OperatorArmConfig>> operator_client_;
  AvatarArmConfig avatar_config_;
  OperatorArmConfig operator_config_;
  std::string arm_;                             // the selected arm's namespace
  std::map<std::string, double> requested_;     // the last Apply's values, until answered
  std::vector<Field> fields_;
  QComboBox* arm_box_ = nullptr;
  QFormLayout* form_ = nullptr;
  QWidget* form_widget_ = nullptr;
  QPushButton* apply_button_ = nullptr;
  QPushButton* resume_button_ = nullptr;
  QLabel* result_ = nullptr;
  QLabel* status_ = nullptr;
};

}  // namespace rviz_plugins
}  // namespace avatar_telemanip
