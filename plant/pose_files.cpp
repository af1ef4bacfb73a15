// Poses kept in text files for the workspace analysis: the station file's mount presets and hand
// poses, read and rewritten in place (every other character of the file kept), and CSV lists of
// hand poses.
#include "avatar_telemanip/plant/workspace_analysis.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace avatar_telemanip {
namespace plant {

// ---------------------------------------------------------------------- station presets

namespace {

// The lines of a text file; the error of a file that cannot be opened starts with owner.
std::vector<std::string> readLines(const std::string& path, const std::string& owner = "") {
  std::ifstream file(path);
  if (!file)
    throw std::runtime_error(owner + "cannot open " + path);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(file, line))
    lines.push_back(line);
  return lines;
}

// Indentation of a line holding a key, or -1 for blank and comment lines.
int keyIndent(const std::string& line) {
  const size_t first = line.find_first_not_of(' ');
  if (first == std::string::npos || line[first] == '#')
    return -1;
  return static_cast<int>(first);
}

bool hasKey(const std::string& line, const std::string& key) {
  const int indent = keyIndent(line);
  return indent >= 0 && line.compare(indent, key.size() + 1, key + ":") == 0;
}

// Line index of the last of a path of block keys ("mounts" -> "initial" -> "left"), and the end
// of its block (the next key line indented no deeper).
int findKeyLine(const std::vector<std::string>& lines,
                const std::string& path,
                const std::vector<std::string>& keys,
                int* block_end) {
  std::string where = path + ": ";
  for (size_t k = 0; k < keys.size(); ++k)
    where += (k ? "." : "") + keys[k];
  int start = 0;
  int end = static_cast<int>(lines.size());
  int found = -1;
  for (const auto& key : keys) {
    found = -1;
    int key_indent = std::numeric_limits<int>::max();
    for (int i = start; i < end; ++i) {
      const int indent = keyIndent(lines[i]);
      if (indent < 0 || indent > key_indent)
        continue;
      key_indent = indent;  // keys of this level: the first one's indentation
      if (hasKey(lines[i], key)) {
        found = i;
        break;
      }
    }
    if (found < 0)
      throw std::runtime_error(where + ": no key '" + key + "'");
    const int indent = keyIndent(lines[found]);
    start = found + 1;
    for (end = start; end < static_cast<int>(lines.size()); ++end) {
      const int next = keyIndent(lines[end]);
      if (next >= 0 && next <= indent)
        break;
    }
  }
  *block_end = end;
  return found;
}

// The bracketed list after "key:" on a line: positions of '[' and ']' and its numbers.
std::vector<double> bracketedList(const std::string& line,
                                  const std::string& key,
                                  const std::string& where,
                                  size_t* open,
                                  size_t* close) {
  const size_t at = line.find(key + ":");
  if (at == std::string::npos)
    throw std::runtime_error(where + ": no '" + key + "'");
  *open = line.find('[', at);
  *close = line.find(']', at);
  if (*open == std::string::npos || *close == std::string::npos || *close < *open) {
    throw std::runtime_error(where + ": '" + key + "' is not a [...] list");
  }
  std::stringstream stream(line.substr(*open + 1, *close - *open - 1));
  std::vector<double> values;
  std::string field;
  while (std::getline(stream, field, ',')) {
    try {
      values.push_back(std::stod(field));
    } catch (const std::exception&) {
      throw std::runtime_error(where + ": '" + key + "' holds a non-number '" + field + "'");
    }
    if (!std::isfinite(values.back())) {
      throw std::runtime_error(where + ": '" + key + "' is not finite");
    }
  }
  return values;
}

Eigen::Vector3d bracketedTriple(const std::string& line,
                                const std::string& key,
                                const std::string& where,
                                size_t* open,
                                size_t* close) {
  const std::vector<double> v = bracketedList(line, key, where, open, close);
  if (v.size() != 3)
    throw std::runtime_error(where + ": '" + key + "' needs three numbers");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

std::string formatNumber(double value) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.4f", value);
  std::string s(text);
  while (s.size() > 1 && s.back() == '0' && s[s.size() - 2] != '.')
    s.pop_back();
  if (s == "-0.0")
    s = "0.0";
  return s;
}

std::string formatList(const Eigen::VectorXd& v) {
  std::string text;
  for (int i = 0; i < v.size(); ++i)
    text += (i ? ", " : "") + formatNumber(v[i]);
  return text;
}

}  // namespace

MountPose readStationPose(const std::string& path, const std::vector<std::string>& keys) {
  const std::vector<std::string> lines = readLines(path);
  int end = 0;
  const int i = findKeyLine(lines, path, keys, &end);
  const std::string where = path + ":" + std::to_string(i + 1);
  size_t open = 0;
  size_t close = 0;
  MountPose mount;
  mount.position_m = bracketedTriple(lines[i], "xyz", where, &open, &close);
  mount.rpy_rad = bracketedTriple(lines[i], "rpy", where, &open, &close);
  return mount;
}

MountPose readMountPreset(const std::string& path,
                          const std::string& preset,
                          const std::string& side) {
  return readStationPose(path, {"mounts", preset, side});
}

void writeMountPreset(const std::string& path,
                      const std::string& preset,
                      const MountPose& left,
                      const MountPose& right,
                      const Eigen::VectorXd& left_home,
                      const Eigen::VectorXd& right_home) {
  std::vector<std::string> lines = readLines(path);
  const struct {
    const char* side;
    const MountPose& mount;
    const Eigen::VectorXd& home;
  } entries[] = {{"left", left, left_home}, {"right", right, right_home}};
  for (const auto& entry : entries) {
    int end = 0;
    const int i = findKeyLine(lines, path, {"mounts", preset, entry.side}, &end);
    const std::string where = path + ":" + std::to_string(i + 1);
    size_t open = 0;
    size_t close = 0;
    bracketedTriple(lines[i], "xyz", where, &open, &close);
    lines[i].replace(open + 1, close - open - 1, formatList(entry.mount.position_m));
    bracketedTriple(lines[i], "rpy", where, &open, &close);
    lines[i].replace(open + 1, close - open - 1, formatList(entry.mount.rpy_rad));
    if (entry.home.size() == 0)
      continue;
    int home_line = -1;
    for (int k = i; k < end && home_line < 0; ++k) {
      if (lines[k].find("home:") != std::string::npos)
        home_line = k;
    }
    if (home_line < 0)
      throw std::runtime_error(where + ": no 'home' in this entry");
    const std::string home_where = path + ":" + std::to_string(home_line + 1);
    const std::vector<double> old =
        bracketedList(lines[home_line], "home", home_where, &open, &close);
    if (static_cast<int>(old.size()) != entry.home.size()) {
      throw std::runtime_error(home_where + ": 'home' has " + std::to_string(old.size()) +
                               " joints, the new one " + std::to_string(entry.home.size()));
    }
    lines[home_line].replace(open + 1, close - open - 1, formatList(entry.home));
  }
  const std::string temporary = path + ".tmp";
  {
    std::ofstream file(temporary);
    if (!file)
      throw std::runtime_error("cannot write " + temporary);
    for (const auto& line : lines)
      file << line << '\n';
    if (!file)
      throw std::runtime_error("cannot write " + temporary);
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    throw std::runtime_error("cannot replace " + path);
  }
}

// ------------------------------------------------------------------------------------ CSV

std::vector<Eigen::Isometry3d> loadPosesCsv(const std::string& path) {
  const std::vector<std::string> lines = readLines(path, "loadPosesCsv: ");
  std::vector<Eigen::Isometry3d> poses;
  int line_number = 0;
  bool header_seen = false;
  for (const std::string& line : lines) {
    ++line_number;
    if (line.empty() || line[0] == '#')
      continue;
    if (!header_seen && line.find_first_of("0123456789") != 0 && line[0] != '-' && line[0] != '+' &&
        line[0] != '.') {
      header_seen = true;
      continue;
    }
    std::stringstream stream(line);
    double v[7];
    for (int i = 0; i < 7; ++i) {
      std::string field;
      if (!std::getline(stream, field, ',')) {
        throw std::runtime_error("loadPosesCsv: " + path + ":" + std::to_string(line_number) +
                                 ": expected 7 values x,y,z,qw,qx,qy,qz");
      }
      try {
        size_t used = 0;
        v[i] = std::stod(field, &used);
      } catch (const std::exception&) {
        throw std::runtime_error("loadPosesCsv: " + path + ":" + std::to_string(line_number) +
                                 ": not a number: '" + field + "'");
      }
      if (!std::isfinite(v[i])) {
        throw std::runtime_error("loadPosesCsv: " + path + ":" + std::to_string(line_number) +
                                 ": non-finite value");
      }
    }
    Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw std::runtime_error("loadPosesCsv: " + path + ":" + std::to_string(line_number) +
                               ": quaternion is not of unit length");
    }
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = q.normalized().toRotationMatrix();
    pose.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    poses.push_back(pose);
  }
  return poses;
}

}  // namespace plant
}  // namespace avatar_telemanip
