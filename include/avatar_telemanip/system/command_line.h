// Command-line values of the tools (tools/*.cpp): numbers within a range and comma-separated
// name lists, refused with a message that names the flag, the value and what it must be.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "avatar_telemanip/plant/station_simulator.h"

namespace avatar_telemanip {
namespace system {

/// A command-line value that is not what its flag takes; what() names both.
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Walks a tool's arguments, each flag with its value:
///   ArgumentWalker args(argc, argv);
///   while (args.next()) {
///     if (args.is("--output-dir")) o.output_dir = args.value();
///     else if (args.is("--delay-ms")) o.delay_ms = args.number(0.0, 1000.0);
///     else args.unknown();
///   }
/// Every refusal is a UsageError naming the flag (the tool prints it with its usage).
class ArgumentWalker {
 public:
  ArgumentWalker(int argc, char** argv) : argc_(argc), argv_(argv) {}
  /// Advances to the next argument; false after the last.
  bool next();
  const std::string& arg() const { return arg_; }
  bool is(const char* flag) const { return arg_ == flag; }
  /// The current flag's value: the next argument.
  std::string value();
  /// The value as a finite number in [lo, hi] (parseNumberArgument).
  double number(double lo, double hi);
  /// Throws UsageError: "unknown argument '<arg>'".
  [[noreturn]] void unknown() const;

 private:
  int argc_;
  char** argv_;
  int i_ = 0;
  std::string arg_;
};

/// `text` (the value of `flag`) as a finite number in [lo, hi]; throws UsageError otherwise.
double parseNumberArgument(const std::string& flag, const std::string& text, double lo, double hi);

/// `text` (the value of `flag`) split at commas, empty names dropped; throws UsageError when no
/// name is left.
std::vector<std::string> parseListArgument(const std::string& flag, const std::string& text);

/// `text` (the value of `flag`): "M" or "M,X,Y,Z", a mass [kg] in [0, 5] and its point in the
/// sensor frame [m] (default (0.03, 0, 0.04): a cable loom beside the hand); throws UsageError.
plant::StationSimulatorConfig::UnmodelledLoad parseUnmodelledLoadArgument(const std::string& flag,
                                                                          const std::string& text);

}  // namespace system
}  // namespace avatar_telemanip
