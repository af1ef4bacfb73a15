#!/usr/bin/python3
"""The ROS-free layers stay ROS-free and the arrows point one way (DESIGN.md, the house).

plant/, control/, station/ and system/ are libraries a non-ROS program can link alone.
On Debian the ROS headers live in /usr/include beside Eigen and Simbody, and catkin puts the
generated message headers on every target's include path, so a ROS include in plant/,
control/ or station/ would compile; this test finds it instead. For every source and public
header of those layers it asks the compiler for the files it includes (g++ -MM, with the
target's own flags from the build), and fails on
  - a file of ROS (under /usr/include/<root> for a ROS package root, under /opt/ros, or a
    generated message header in the devel space), or any file that includes <ros/...>;
  - a header of this package from a layer above (plant sees plant; control sees plant and
    control; station sees plant, control and station; system sees those and system, so no
    folder includes nodelets/ but the nodelets).

    /usr/bin/python3 test/scripts/test_ros_free_layers.py --junit FILE [--build-dir DIR]
"""
import glob
import os
import re
import shlex
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_test_support import run_cases, script_arguments  # noqa: E402

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
LAYERS = {"plant": ["plant"], "control": ["plant", "control"],
          "station": ["plant", "control", "station"],
          "system": ["plant", "control", "station", "system"]}
ROS_ROOTS = {
    "ros", "roscpp", "rosconsole", "rosconsole_bridge", "rosbag", "rosgraph_msgs", "roslib",
    "rospack", "rostest", "xmlrpcpp", "class_loader", "pluginlib", "nodelet", "std_msgs",
    "std_srvs", "geometry_msgs", "sensor_msgs", "visualization_msgs", "diagnostic_msgs",
    "diagnostic_updater", "dynamic_reconfigure", "tf2", "tf2_ros", "tf2_eigen", "tf2_msgs",
    "tf2_geometry_msgs", "interactive_markers", "message_filters", "actionlib", "urdf",
    "kdl_parser", "realtime_tools", "rviz", "ament_index_cpp",
}
ROS_INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]ros/', re.M)


def target_flags(build_dir, layer):
    """The compile flags of the layer's library target, as the build uses them."""
    path = os.path.join(build_dir, "CMakeFiles", "avatar_telemanip_%s.dir" % layer, "flags.make")
    flags = []
    with open(path) as f:
        for line in f:
            for key in ("CXX_DEFINES", "CXX_INCLUDES", "CXX_FLAGS"):
                if line.startswith(key + " ="):
                    flags += shlex.split(line.split("=", 1)[1])
    return flags


def dependencies(flags, path):
    out = subprocess.run(["g++", "-MM", "-x", "c++"] + flags + [path], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    if out.returncode != 0:
        raise RuntimeError("g++ -MM %s failed:\n%s" % (path, out.stderr[-2000:]))
    text = out.stdout.replace("\\\n", " ")
    return [os.path.normpath(p) for p in text.split(":", 1)[1].split()]


def offence(dep, layer, build_dir):
    """Why `dep` may not be seen from `layer`, or None."""
    own = os.path.join(ROOT, "include", "avatar_telemanip") + os.sep
    if dep.startswith(own):
        folder = dep[len(own):].split(os.sep)[0]
        if folder not in LAYERS[layer]:
            return "a header of %s/ (above %s/)" % (folder, layer)
        return None
    if dep.startswith(os.path.join(build_dir, "devel", "include") + os.sep):
        return "a generated ROS message or config header"
    if dep.startswith("/opt/ros/"):
        return "a ROS header"
    if dep.startswith("/usr/include/"):
        root = dep[len("/usr/include/"):].split(os.sep)[0]
        if root in ROS_ROOTS:
            return "a header of the ROS package '%s'" % root
    try:
        with open(dep, errors="replace") as f:
            if ROS_INCLUDE.search(f.read()):
                return "a header that includes <ros/...>"
    except OSError:
        pass
    return None


def check_layer(build_dir, layer, case):
    flags = target_flags(build_dir, layer)
    files = sorted(glob.glob(os.path.join(ROOT, layer, "*.cpp")) +
                   glob.glob(os.path.join(ROOT, layer, "*.h")) +
                   glob.glob(os.path.join(ROOT, "include", "avatar_telemanip", layer, "*.h")))
    if not files:
        raise RuntimeError("no sources in %s/" % layer)
    problems = []
    for path in files:
        for dep in dependencies(flags, path):
            why = offence(dep, layer, build_dir)
            if why:
                problems.append("%s includes %s: %s" % (os.path.relpath(path, ROOT), dep, why))
    case.note("%s/: %d files checked" % (layer, len(files)))
    if problems:
        case.failure = "\n".join(problems[:40])


def self_check(build_dir, case):
    """The check finds a ROS include and an upward include (it would fail if broken)."""
    flags = target_flags(build_dir, "control")
    probe = os.path.join(build_dir, "ros_free_probe.cpp")
    found = {}
    for name, text, layer in (
            ("ros", "#include <ros/time.h>\n", "control"),
            ("message", '#include "avatar_telemanip/ArmState.h"\n', "control"),
            ("upward", '#include "avatar_telemanip/station/ft_tare.h"\n', "plant")):
        with open(probe, "w") as f:
            f.write(text)
        found[name] = any(offence(d, layer, build_dir) for d in dependencies(flags, probe))
    os.remove(probe)
    missed = [n for n, hit in found.items() if not hit]
    case.note("probes found: %s" % ", ".join(n for n, hit in found.items() if hit))
    if missed:
        case.failure = "the check does not see: " + ", ".join(missed)


def main():
    junit, build_dir = script_arguments(__doc__)
    return run_cases(junit, "ros_free_layers",
                     [("the_check_sees_ros_and_upward_includes", lambda c: self_check(build_dir, c))] +
                     [("%s_is_ros_free_and_includes_no_layer_above" % layer,
                       (lambda l: lambda c: check_layer(build_dir, l, c))(layer))
                      for layer in LAYERS])


if __name__ == "__main__":
    sys.exit(main())
