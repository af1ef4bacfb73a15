#include "avatar_telemanip/control/parameter_checks.h"

#include <sstream>
#include <stdexcept>

namespace avatar_telemanip {
namespace control {

void require(bool ok, const char* owner, const char* name, const char* range) {
  if (!ok) {
    throw std::invalid_argument(std::string(owner) + "." + name + " must be " + range);
  }
}

void invalidValue(const char* owner,
                  const std::string& name,
                  double value,
                  const std::string& range) {
  std::ostringstream msg;
  msg << owner << ": " << name << " = " << value << " must be " << range;
  throw std::invalid_argument(msg.str());
}

void valueNotIn(const char* owner,
                const std::string& name,
                double value,
                const std::string& interval) {
  throw std::invalid_argument(std::string(owner) + ": " + name + " = " + std::to_string(value) +
                              " must lie in " + interval);
}

void valueOutside(const std::string& name, double value, const std::string& interval) {
  throw std::invalid_argument(name + " = " + std::to_string(value) + " is outside " + interval);
}

}  // namespace control
}  // namespace avatar_telemanip
