// Names of enumerators, written as a table per enum that pairs each enumerator with its name, and
// one lookup for all of them (ROS-free; every layer's toString() uses it).
#pragma once

#include <cstddef>

namespace avatar_telemanip {

template <typename Enum>
struct EnumName {
  Enum value;
  const char* name;
};

/// The name `table` gives `value`; "unknown" for a value the table does not list (a corrupted
/// one).
template <typename Enum, std::size_t N>
const char* nameOf(Enum value, const EnumName<Enum> (&table)[N]) {
  for (const EnumName<Enum>& entry : table) {
    if (entry.value == value)
      return entry.name;
  }
  return "unknown";
}

}  // namespace avatar_telemanip
