#include "avatar_telemanip/rviz/tuning_panel.h"

#include <cmath>
#include <cstdio>
#include <functional>

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QVBoxLayout>

#include <pluginlib/class_list_macros.hpp>
#include <std_srvs/Trigger.h>

namespace avatar_telemanip {
namespace rviz_plugins {

namespace {

/// A tuned value of a reconfigure Config: its name in the .cfg, range, decimals, and access.
template <typename Config>
struct Tunable {
  const char* name;
  double min, max;
  int decimals;
  std::function<double(const Config&)> get;
  std::function<void(Config&, double)> set;
};

#define AT_TUNABLE(Config, field, lo, hi, decimals)                                      \
  Tunable<Config> {                                                                       \
    #field, lo, hi, decimals, [](const Config& c) { return static_cast<double>(c.field); }, \
        [](Config& c, double v) { c.field = static_cast<decltype(c.field)>(v); }           \
  }

const std::vector<Tunable<AvatarArmConfig>>& avatarTunables() {
  static const std::vector<Tunable<AvatarArmConfig>> t{
      AT_TUNABLE(AvatarArmConfig, translational_stiffness, 0.0, 4000.0, 0),
      AT_TUNABLE(AvatarArmConfig, rotational_stiffness, 0.0, 300.0, 1),
      AT_TUNABLE(AvatarArmConfig, damping_ratio, 0.1, 2.0, 2),
      AT_TUNABLE(AvatarArmConfig, nullspace_stiffness, 0.0, 50.0, 1)};
  return t;
}

const std::vector<Tunable<OperatorArmConfig>>& operatorTunables() {
  static const std::vector<Tunable<OperatorArmConfig>> t{
      AT_TUNABLE(OperatorArmConfig, feedback_gain, 0.0, 10.0, 2),
      AT_TUNABLE(OperatorArmConfig, command_gain, 0.0, 10.0, 2),
      AT_TUNABLE(OperatorArmConfig, position_threshold, 0.01, 0.5, 3),
      AT_TUNABLE(OperatorArmConfig, velocity_threshold, 0.05, 2.0, 3),
      AT_TUNABLE(OperatorArmConfig, avatar_velocity_threshold, 0.05, 2.0, 3),
      AT_TUNABLE(OperatorArmConfig, observer_bin, 1.0, 255.0, 0),
      AT_TUNABLE(OperatorArmConfig, observer_min, 0.0, 100000.0, 0),
      AT_TUNABLE(OperatorArmConfig, observer_max, 1.0, 1000000.0, 0),
      AT_TUNABLE(OperatorArmConfig, nullspace_stiffness, 0.0, 50.0, 1)};
  return t;
}

#undef AT_TUNABLE

bool isAvatar(const std::string& arm) { return arm.rfind("/avatar/", 0) == 0; }

template <typename Config>
std::map<std::string, double> values(const std::vector<Tunable<Config>>& tunables,
                                     const Config& config) {
  std::map<std::string, double> v;
  for (const Tunable<Config>& t : tunables)
    v[t.name] = t.get(config);
  return v;
}

/// The diagnostics keys shown per arm, in order (the arm nodelets' names for them).
const char* kStatusKeys[] = {"state",          "status", "controller",
                             "last stop reason", "loop rate [Hz]", "beta",
                             "F/T share",      "F/T sample age median [us]", "feedback fade"};

}  // namespace

const std::vector<std::string>& TuningPanel::arms() {
  static const std::vector<std::string> a{"/avatar/left_arm", "/avatar/right_arm",
                                          "/operator/left_arm", "/operator/right_arm"};
  return a;
}

TuningPanel::TuningPanel(QWidget* parent) : rviz::Panel(parent) {
  auto* layout = new QVBoxLayout(this);
  arm_box_ = new QComboBox(this);
  arm_box_->setObjectName("arm");
  for (const std::string& arm : arms())
    arm_box_->addItem(QString::fromStdString(arm));
  layout->addWidget(arm_box_);
  form_widget_ = new QWidget(this);
  form_ = new QFormLayout(form_widget_);
  layout->addWidget(form_widget_);
  auto* buttons = new QHBoxLayout();
  apply_button_ = new QPushButton("Apply", this);
  apply_button_->setObjectName("apply");
  resume_button_ = new QPushButton("Resume", this);
  resume_button_->setObjectName("resume");
  resume_button_->setToolTip("the avatar arm's ~resume: recovery after repeated contact stops");
  buttons->addWidget(apply_button_);
  buttons->addWidget(resume_button_);
  layout->addLayout(buttons);
  result_ = new QLabel(this);
  result_->setObjectName("result");
  result_->setWordWrap(true);
  layout->addWidget(result_);
  status_ = new QLabel(this);
  status_->setObjectName("status");
  status_->setWordWrap(true);
  layout->addWidget(status_);
  layout->addStretch();
  connect(arm_box_, SIGNAL(currentIndexChanged(int)), this, SLOT(selectArm(int)));
  connect(apply_button_, SIGNAL(clicked()), this, SLOT(apply()));
  connect(resume_button_, SIGNAL(clicked()), this, SLOT(resume()));
  diagnostics_sub_ = nh_.subscribe("/diagnostics", 20, &TuningPanel::onDiagnostics, this);
  selectArm(0);
}

TuningPanel::~TuningPanel() = default;

void TuningPanel::buildFields(bool avatar) {
  while (form_->rowCount() > 0)
    form_->removeRow(0);
  fields_.clear();
  auto add = [&](const char* name, double lo, double hi, int decimals) {
    Field f;
    f.name = name;
    f.box = new QDoubleSpinBox(form_widget_);
    f.box->setObjectName(name);
    f.box->setRange(lo, hi);
    f.box->setDecimals(decimals);
    f.box->setEnabled(false);  // until the server's configuration came
    form_->addRow(name, f.box);
    fields_.push_back(f);
  };
  if (avatar) {
    for (const auto& t : avatarTunables())
      add(t.name, t.min, t.max, t.decimals);
  } else {
    for (const auto& t : operatorTunables())
      add(t.name, t.min, t.max, t.decimals);
  }
}

void TuningPanel::selectArm(int index) {
  if (index < 0 || index >= static_cast<int>(arms().size()))
    return;
  arm_ = arms()[static_cast<std::size_t>(index)];
  avatar_client_.reset();
  operator_client_.reset();
  requested_.clear();
  result_->setText(QString::fromStdString("waiting for " + arm_ + "'s tuning server"));
  const bool avatar = isAvatar(arm_);
  buildFields(avatar);
  resume_button_->setEnabled(avatar);
  if (avatar) {
    avatar_client_ = std::make_unique<dynamic_reconfigure::Client<AvatarArmConfig>>(
        arm_, boost::bind(&TuningPanel::onAvatarConfig, this, boost::placeholders::_1));
  } else {
    operator_client_ = std::make_unique<dynamic_reconfigure::Client<OperatorArmConfig>>(
        arm_, boost::bind(&TuningPanel::onOperatorConfig, this, boost::placeholders::_1));
  }
  Q_EMIT configChanged();
}

void TuningPanel::onAvatarConfig(const AvatarArmConfig& config) {
  avatar_config_ = config;
  showInForce(values(avatarTunables(), config));
}

void TuningPanel::onOperatorConfig(const OperatorArmConfig& config) {
  operator_config_ = config;
  showInForce(values(operatorTunables(), config));
}

void TuningPanel::showInForce(const std::map<std::string, double>& in_force) {
  for (Field& f : fields_) {
    const auto it = in_force.find(f.name);
    if (it == in_force.end())
      continue;
    const bool edited = f.known && std::abs(f.box->value() - f.shown) > 1e-12 &&
                        requested_.count(f.name) == 0;
    f.in_force = it->second;
    f.known = true;
    f.box->setEnabled(true);
    if (!edited) {  // a value being edited stays as typed until Apply
      f.box->setValue(f.in_force);
      f.shown = f.box->value();
    }
    f.box->setToolTip(QString("in force: %1").arg(f.in_force));
  }
  if (requested_.empty() && result_->text().startsWith("waiting"))
    result_->setText(QString::fromStdString(arm_ + ": values in force"));
  reportRefusals();
}

void TuningPanel::apply() {
  requested_.clear();
  for (const Field& f : fields_)
    if (f.known && std::abs(f.box->value() - f.shown) > 1e-12)
      requested_[f.name] = f.box->value();
  if (requested_.empty()) {
    result_->setText("nothing changed");
    return;
  }
  bool sent = false;
  if (avatar_client_) {
    AvatarArmConfig c = avatar_config_;
    for (const auto& t : avatarTunables())
      if (requested_.count(t.name))
        t.set(c, requested_[t.name]);
    sent = avatar_client_->setConfiguration(c);  // c: the server's reply, the config in force
    if (sent)
      onAvatarConfig(c);
  } else if (operator_client_) {
    OperatorArmConfig c = operator_config_;
    for (const auto& t : operatorTunables())
      if (requested_.count(t.name))
        t.set(c, requested_[t.name]);
    sent = operator_client_->setConfiguration(c);
    if (sent)
      onOperatorConfig(c);
  }
  if (!sent) {
    result_->setText(
        QString::fromStdString("not sent: " + arm_ + "'s tuning server does not answer"));
    requested_.clear();
    return;
  }
}

void TuningPanel::reportRefusals() {
  if (requested_.empty())
    return;
  std::string taken, refused;
  for (Field& f : fields_) {
    const auto it = requested_.find(f.name);
    if (it == requested_.end())
      continue;
    char text[160];
    // Taken when the value in force is the one asked for, to the field's last digit.
    const double step = std::pow(10.0, -f.box->decimals());
    if (std::abs(f.in_force - it->second) <= 0.5 * step) {
      std::snprintf(text, sizeof(text), "%s%s = %g", taken.empty() ? "" : ", ", f.name.c_str(),
                    f.in_force);
      taken += text;
    } else {
      std::snprintf(text, sizeof(text), "%s%s = %g refused (in force: %g)",
                    refused.empty() ? "" : "; ", f.name.c_str(), it->second, f.in_force);
      refused += text;
      f.box->setValue(f.in_force);
      f.shown = f.box->value();
    }
  }
  std::string text;
  if (!taken.empty())
    text = "applied: " + taken;
  if (!refused.empty())
    text += (text.empty() ? "" : "\n") + std::string("refused by the controller: ") + refused;
  result_->setText(QString::fromStdString(text));
  requested_.clear();
}

void TuningPanel::resume() {
  if (!isAvatar(arm_))
    return;
  std_srvs::Trigger call;
  const std::string service = arm_ + "/resume";
  if (ros::service::call(service, call))
    result_->setText(QString::fromStdString(service + ": " + call.response.message));
  else
    result_->setText(QString::fromStdString(service + " does not answer"));
}

void TuningPanel::onDiagnostics(const diagnostic_msgs::DiagnosticArray::ConstPtr& msg) {
  // The arm's status is named "<nodelet name>: <station> <side> arm".
  const std::string station = isAvatar(arm_) ? "avatar" : "operator";
  const std::string side = arm_.find("left") != std::string::npos ? "left" : "right";
  const std::string suffix = station + " " + side + " arm";
  for (const diagnostic_msgs::DiagnosticStatus& s : msg->status) {
    if (s.name.size() < suffix.size() ||
        s.name.compare(s.name.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    std::string text = s.message;
    for (const char* key : kStatusKeys)
      for (const diagnostic_msgs::KeyValue& kv : s.values)
        if (kv.key == key)
          text += "\n" + kv.key + ": " + kv.value;
    status_->setText(QString::fromStdString(text));
  }
}

void TuningPanel::load(const rviz::Config& config) {
  rviz::Panel::load(config);
  QString arm;
  if (config.mapGetString("Arm", &arm)) {
    const int index = arm_box_->findText(arm);
    if (index >= 0)
      arm_box_->setCurrentIndex(index);
  }
}

void TuningPanel::save(rviz::Config config) const {
  rviz::Panel::save(config);
  config.mapSetValue("Arm", arm_box_->currentText());
}

}  // namespace rviz_plugins
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::rviz_plugins::TuningPanel, rviz::Panel)
