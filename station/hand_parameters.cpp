#include "avatar_telemanip/station/hand_parameters.h"

#include <fstream>
#include <stdexcept>
#include <vector>

#include "avatar_telemanip/station/checked_read.h"

namespace avatar_telemanip {
namespace station {

namespace {

void readCheckedFingers(const ParameterSource& source, const std::string& key,
                        control::AvatarHandParameters& p,
                        std::array<double, control::kGloveFingers>& field) {
  std::vector<double> v(field.begin(), field.end());
  readOptional(source, key, v, static_cast<std::size_t>(control::kGloveFingers));
  const std::array<double, control::kGloveFingers> previous = field;
  for (int f = 0; f < control::kGloveFingers; ++f)
    field[f] = v[static_cast<std::size_t>(f)];
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    field = previous;
    throw ParameterError("parameter '" + source.qualified(key) + "' refused: " + e.what());
  }
}

}  // namespace

void loadAvatarHandParameters(const ParameterSource& source, AvatarHandStationParameters& p) {
  control::AvatarHandParameters& c = p.controller;
  readChecked(source, "comm_timeout_s", c, c.comm_timeout_s);
  readChecked(source, "max_sample_age_s", c, c.max_sample_age_s);
  readChecked(source, "future_stamp_tolerance_s", c, c.future_stamp_tolerance_s);
  readCheckedFingers(source, "brake_on_current_a", c, c.brake_on_current_a);
  readCheckedFingers(source, "brake_off_current_a", c, c.brake_off_current_a);

  const char* names[] = {"calibration/open_hand", "calibration/fist",
                         "calibration/thumb_opposed"};
  int present = 0;
  for (const char* name : names)
    present += source.has(name) ? 1 : 0;
  if (present == 0)
    return;
  if (present != 3)
    throw ParameterError("parameters '" + source.qualified("calibration") +
                         "/{open_hand, fist, thumb_opposed}': give all three poses or none");
  std::array<control::HandCalibration, 3> poses;
  for (int i = 0; i < 3; ++i) {
    control::GloveVector v = control::GloveVector::Zero();
    readOptional(source, names[i], v);
    poses[static_cast<std::size_t>(i)].glove_rad = v;
  }
  p.calibration = poses;
}

void loadOperatorHandParameters(const ParameterSource& source,
                                control::OperatorHandParameters& p) {
  readChecked(source, "brake_timeout_s", p, p.timeout_s);
  readChecked(source, "brake_max_age_s", p, p.max_age_s);
}

std::string handDescriptionPath(const std::string& source_dir, const std::string& end_effector) {
  return source_dir + "/config/hands/" + end_effector + ".yaml";
}

control::HandMapping avatarHandMapping(const std::string& source_dir,
                                       const std::string& end_effector,
                                       const AvatarHandStationParameters& p) {
  const std::string path = handDescriptionPath(source_dir, end_effector);
  if (!std::ifstream(path))
    throw std::invalid_argument("end-effector '" + end_effector + "' has no hand description ('" +
                                path + "' cannot be opened)");
  control::HandMapping mapping = control::HandMapping::fromDescription(
      plant::readHandDescription(path));
  if (p.calibration) {
    const std::array<control::HandCalibration, 3>& c = *p.calibration;
    mapping.calibrate(c[0], c[1], c[2]);
  }
  return mapping;
}

}  // namespace station
}  // namespace avatar_telemanip
