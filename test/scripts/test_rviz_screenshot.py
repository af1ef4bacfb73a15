#!/usr/bin/env python3
"""rviz draws both stations' robots with the shipped configuration, on a headless X server.

Starts Xvfb on a free display (Xvfb picks it, -displayfd), a master on a free port, both
stations' descriptions with robot_state_publisher (launch/description.launch) and
launch/rviz.launch with config/avatar_telemanip.rviz, in the devel space's environment, with
Mesa's software renderer (LIBGL_ALWAYS_SOFTWARE=1). A helper node publishes each station's home
joint configuration (config/stations/<station>.yaml) and reports when tf gives both stations'
hands in rviz's fixed frame. The test then takes screenshots of the X screen until rviz's 3D
view stops changing, and counts the pixels that are neither rviz's background nor its grid
(both colours read from the .rviz file) in the left and in the right half of the view: the
operator station is drawn on the left, the avatar station on the right, and each must cover at
least MIN_ROBOT_SHARE of its half. The shipped configuration's panel of the package
(avatar_telemanip/TuningPanel) must load (no pluginlib error for it in rviz's log). Then the
same with rviz.launch mode:=3 (the VR controller: no operator arm runs, scripts/rviz_mode.py
turns the operator station's model off): the operator's half as blank as the blank reference
(at most MAX_BLANK_SHARE), the avatar's drawn.

Usage: /usr/bin/python3 test/scripts/test_rviz_screenshot.py --junit FILE [--build-dir DIR]
       [--write-doc] [--blank] [--keep]
--write-doc copies the screenshot to doc/rviz.png in the source tree; --blank starts rviz
without the stations' descriptions (the blank reference: the test must then fail); --keep
keeps the temporary folder (screenshot, logs), which is also kept when the test fails.
"""

import argparse
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
import xmlrpc.client

import numpy as np
import yaml

from script_test_support import (Case, Processes, devel_env, find_build_dir, free_port, write_junit)

PACKAGE = "avatar_telemanip"
ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
RVIZ_CONFIG = os.path.join(ROOT, "config", "avatar_telemanip.rviz")
DOC_IMAGE = os.path.join(ROOT, "doc", "rviz.png")
SCREEN = "1280x800x24"  # the window geometry of the shipped .rviz file

# Share of a half of the 3D view covered by robot pixels (neither background nor grid).
# Measured on this machine with the shipped config, 1280x800 screen, 900x709 pixel 3D view:
#   both stations at home:                      left (operator) 0.0222, right (avatar) 0.0522;
#   blank reference (--blank: rviz without the descriptions, the grid alone): 0.0002, 0.0001;
#   no joint states (fixed links only: torso, mounts, table, no arms):  0.0049, 0.0393.
# The threshold sits at less than half the smaller share drawn and 50 times the blank one.
MIN_ROBOT_SHARE = 0.010
MAX_BLANK_SHARE = 0.003  # mode 3: the operator station's half, its model off
COLOUR_TOLERANCE = 8  # [0..255] per channel: a pixel this close to a reference colour matches it
MIN_VIEW_SHARE_OF_BACKGROUND = 0.3  # a row or column of the 3D view is mostly background

START_TIMEOUT_S = 30.0  # Xvfb, the master, tf of both stations
DRAW_TIMEOUT_S = 60.0  # rviz's window appears and its view stops changing
POLL_PERIOD_S = 0.5
STABLE_POLLS = 3  # identical consecutive views that count as "drawn"

HOME_STATES = r"""
import sys, time, xml.etree.ElementTree as ET
import rospy, tf2_ros, yaml
from sensor_msgs.msg import JointState
root, fixed_frame = sys.argv[1], sys.argv[2]
rospy.init_node("home_joint_states", disable_signals=True)
pubs, hands = [], []
for station in ("avatar", "operator"):
    with open("%s/config/stations/%s.yaml" % (root, station)) as f:
        arms = yaml.safe_load(f)["arms"]
    while not rospy.has_param("/%s/robot_description" % station):  # set by roslaunch
        time.sleep(0.1)
    urdf = ET.fromstring(rospy.get_param("/%s/robot_description" % station))
    msg = JointState()
    for joint in urdf.iter("joint"):
        if joint.get("type") == "fixed":
            continue
        name = joint.get("name")
        parts = name.split("/")  # <station>/<side>/joint<i> for the arms
        limit = joint.find("limit")
        value = 0.0
        if limit is not None:
            value = min(max(0.0, float(limit.get("lower", 0.0))), float(limit.get("upper", 0.0)))
        if len(parts) == 3 and parts[2].startswith("joint"):
            value = arms[parts[1]]["home"][int(parts[2][len("joint"):]) - 1]
        msg.name.append(name)
        msg.position.append(value)
    pubs.append((rospy.Publisher("/%s/joint_states" % station, JointState, queue_size=1), msg))
    hands += ["%s/%s/hand" % (station, side) for side in ("left", "right")]
buffer = tf2_ros.Buffer()
listener = tf2_ros.TransformListener(buffer)
ready = False
rate = rospy.Rate(10)
while not rospy.is_shutdown():
    for pub, msg in pubs:
        msg.header.stamp = rospy.Time.now()
        pub.publish(msg)
    if not ready and all(buffer.can_transform(fixed_frame, h, rospy.Time(0)) for h in hands):
        ready = True
        print("tf ready", flush=True)
    rate.sleep()
"""


def rviz_colours(path):
    """Background colour, and the colour the grid blends to over it, from a .rviz file."""
    with open(path) as f:
        cfg = yaml.safe_load(f)
    manager = cfg["Visualization Manager"]

    def rgb(text):
        return np.array([float(v) for v in str(text).split(";")])

    background = rgb(manager["Global Options"]["Background Color"])
    grids = [d for d in manager["Displays"] if d.get("Class") == "rviz/Grid"]
    grid = None
    if grids:
        alpha = float(grids[0].get("Alpha", 1.0))
        grid = background + alpha * (rgb(grids[0]["Color"]) - background)
    return background, grid


def find_view(image, background):
    """The 3D view's rectangle (x0, x1, y0, y1): the rows and columns that are mostly background."""
    is_background = np.all(np.abs(image - background) <= COLOUR_TOLERANCE, axis=2)
    columns = np.nonzero(is_background.mean(axis=0) > MIN_VIEW_SHARE_OF_BACKGROUND)[0]
    if len(columns) == 0:
        return None
    x0, x1 = columns[0], columns[-1] + 1
    rows = np.nonzero(is_background[:, x0:x1].mean(axis=1) > MIN_VIEW_SHARE_OF_BACKGROUND)[0]
    if len(rows) == 0:
        return None
    return x0, x1, rows[0], rows[-1] + 1


def robot_shares(view, background, grid):
    """Shares of the left and the right half of the view that are neither background nor grid."""
    differs = np.abs(view - background).max(axis=2) > COLOUR_TOLERANCE
    robot = differs
    if grid is not None:
        # grid lines: neutral greys between the background and the grid's blended colour
        neutral = np.ptp(view, axis=2) <= COLOUR_TOLERANCE
        low = np.minimum(background, grid).min() - COLOUR_TOLERANCE
        high = np.maximum(background, grid).max() + COLOUR_TOLERANCE
        brightness = view.max(axis=2)
        robot = differs & ~(neutral & (brightness >= low) & (brightness <= high))
    half = view.shape[1] // 2
    return robot[:, :half].mean(), robot[:, half:].mean()


def grab(display):
    from PIL import ImageGrab  # python3-pil, built with XCB
    return ImageGrab.grab(xdisplay=display)


def start_xvfb(procs, work):
    read_fd, write_fd = os.pipe()
    p = procs.start("xvfb", ["Xvfb", "-displayfd", str(write_fd), "-screen", "0", SCREEN,
                             "-nolisten", "tcp", "-noreset"],
                    {"PATH": "/usr/sbin:/usr/bin:/sbin:/bin"}, pass_fds=(write_fd,))
    os.close(write_fd)
    deadline = time.time() + START_TIMEOUT_S
    text = b""
    with os.fdopen(read_fd, "rb", buffering=0) as pipe:
        os.set_blocking(pipe.fileno(), False)
        while not text.endswith(b"\n") and time.time() < deadline and p.poll() is None:
            try:
                chunk = pipe.read()
            except BlockingIOError:
                chunk = None
            if chunk:
                text += chunk
            elif chunk == b"":
                break
            else:
                time.sleep(0.05)
    if not text.strip().isdigit():
        raise RuntimeError("Xvfb did not start (package xvfb; exit %s):\n%s"
                           % (p.poll(), procs.log("xvfb")))
    return ":" + text.decode().strip()


def launch_file(work, blank, mode=1):
    stations = "" if blank else "".join(
        '  <include file="$(find %s)/launch/description.launch">\n'
        '    <arg name="station" value="%s"/>\n  </include>\n' % (PACKAGE, s)
        for s in ("avatar", "operator"))
    path = os.path.join(work, "rviz_screenshot.launch")
    with open(path, "w") as f:
        f.write('<launch>\n%s  <include file="$(find %s)/launch/rviz.launch">\n'
                '    <arg name="config" value="%s"/>\n    <arg name="mode" value="%d"/>\n'
                '  </include>\n</launch>\n' % (stations, PACKAGE, RVIZ_CONFIG, mode))
    return path


def wait_for_master(uri, deadline):
    master = xmlrpc.client.ServerProxy(uri)
    while time.time() < deadline:
        try:
            master.getSystemState("/rviz_screenshot")
            return master
        except OSError:
            time.sleep(0.1)
    return None


def wait_for_line(proc, expected, deadline):
    text = b""
    while time.time() < deadline and proc.poll() is None:
        if select.select([proc.stdout], [], [], 0.1)[0]:
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                return False
            text += chunk
            if expected.encode() in text:
                return True
    return False


def wait_until_drawn(display, background, deadline, procs):
    """Screenshots until the 3D view is unchanged for STABLE_POLLS polls; the last one."""
    previous, same, image, view = None, 0, None, None
    error = "no screenshot"
    while time.time() < deadline:
        try:
            image = grab(display)
        except Exception as e:  # the X server went away, or PIL lacks XCB
            error = "screenshot of %s failed: %s: %s" % (display, type(e).__name__, e)
            time.sleep(POLL_PERIOD_S)
            continue
        pixels = np.asarray(image.convert("RGB")).astype(int)
        rect = find_view(pixels, background)
        if rect is not None:
            x0, x1, y0, y1 = rect
            current = pixels[y0:y1, x0:x1]
            if previous is not None and previous.shape == current.shape and \
                    np.array_equal(previous, current):
                same += 1
                if same >= STABLE_POLLS - 1:
                    return image, current, rect, None
            else:
                same = 0
            previous, view = current, current
        else:
            error = "no 3D view of rviz's background colour on the screen"
        time.sleep(POLL_PERIOD_S)
    return image, view, None, ("rviz did not start, or its 3D view did not settle, within %.0f s "
                               "(%s)\n%s" % (DRAW_TIMEOUT_S, error, procs.log("roslaunch")))


def run(build_dir, cases, args, mode=1):
    """mode 3: rviz.launch mode:=3, the operator station's model off (scripts/rviz_mode.py): its
    half of the view must then be as blank as the blank reference's, the avatar's drawn."""
    work = tempfile.mkdtemp(prefix="avatar_telemanip_rviz_")
    suffix = "" if mode == 1 else "_in_mode_%d" % mode
    procs = Processes(work)
    keep = args.keep
    try:
        case = Case("xvfb_master_and_tf_start" + suffix)
        cases.append(case)
        t0 = time.time()
        display = start_xvfb(procs, work)
        port = free_port()
        ros_home = os.path.join(work, "ros_home")
        os.makedirs(ros_home)
        runtime_dir = os.path.join(work, "runtime")
        os.makedirs(runtime_dir, mode=0o700)
        env = devel_env(build_dir, port, ros_home, {
            "DISPLAY": display,
            "LIBGL_ALWAYS_SOFTWARE": "1",
            "XDG_RUNTIME_DIR": runtime_dir,
            "QT_X11_NO_MITSHM": "1",
        })
        procs.start("roscore", ["roscore", "-p", str(port)], env)
        deadline = time.time() + START_TIMEOUT_S
        master = wait_for_master(env["ROS_MASTER_URI"], deadline)
        if master is None:
            case.failure = "the master did not start on port %d:\n%s" % (port,
                                                                         procs.log("roscore"))
            return
        procs.start("roslaunch", ["roslaunch", launch_file(work, args.blank, mode)], env)
        with open(RVIZ_CONFIG) as f:
            fixed_frame = yaml.safe_load(f)["Visualization Manager"]["Global Options"][
                "Fixed Frame"]
        if not args.blank:
            helper = procs.start("home_joint_states",
                                 ["/usr/bin/python3", "-c", HOME_STATES, ROOT, fixed_frame], env,
                                 stdout=subprocess.PIPE)
            if not wait_for_line(helper, "tf ready", deadline):
                case.failure = ("tf of both stations' hands in %s not available within %.0f s:"
                                "\n%s\n%s" % (fixed_frame, START_TIMEOUT_S,
                                              procs.log("home_joint_states"),
                                              procs.log("roslaunch")))
                return
        case.seconds = time.time() - t0
        case.output = "display %s, master port %d\n" % (display, port)

        case = Case("both_stations_robots_drawn" if mode == 1 else
                    "the_avatar_drawn_and_the_operators_arms_not" + suffix)
        cases.append(case)
        t0 = time.time()
        background, grid = rviz_colours(RVIZ_CONFIG)
        image, view, rect, error = wait_until_drawn(display, background,
                                                    time.time() + DRAW_TIMEOUT_S, procs)
        case.seconds = time.time() - t0
        shot = os.path.join(work, "rviz.png")
        if image is not None:
            image.save(shot)
        if error:
            case.failure = error
            return
        left, right = robot_shares(view, background, grid)
        x0, x1, y0, y1 = rect
        case.output = ("3D view %dx%d at (%d, %d); robot pixels: left half (operator) %.4f, "
                       "right half (avatar) %.4f (minimum %.4f); screenshot %s\n"
                       % (x1 - x0, y1 - y0, x0, y0, left, right, MIN_ROBOT_SHARE, shot))
        print(case.output, end="")
        if mode == 3:
            # No operator arm runs: its model is off (a blank half: 0.0002 in the reference).
            if left > MAX_BLANK_SHARE or right < MIN_ROBOT_SHARE:
                case.failure = ("mode 3: the operator's half covers %.4f (at most %.4f), the "
                                "avatar's %.4f (at least %.4f); screenshot %s"
                                % (left, MAX_BLANK_SHARE, right, MIN_ROBOT_SHARE, shot))
                keep = True
            return
        if left < MIN_ROBOT_SHARE or right < MIN_ROBOT_SHARE:
            case.failure = ("a station's robots are not drawn: robot pixels cover %.4f of the "
                            "left half (operator) and %.4f of the right half (avatar), minimum "
                            "%.4f each; screenshot %s" % (left, right, MIN_ROBOT_SHARE, shot))
            keep = True
        elif args.write_doc:
            os.makedirs(os.path.dirname(DOC_IMAGE), exist_ok=True)
            shutil.copyfile(shot, DOC_IMAGE)
            print("wrote", DOC_IMAGE)

        # The package's own panel (avatar_telemanip/TuningPanel) is in the shipped config: rviz
        # logs a pluginlib error when it cannot load it, and draws an error text in its place.
        case = Case("the_packages_rviz_panel_loads")
        cases.append(case)
        log = procs.log("roslaunch", 200000)
        failed = [l for l in log.splitlines()
                  if "PluginlibFactory" in l and "'%s/" % PACKAGE in l]
        if failed:
            case.failure = "rviz could not load the package's panel:\n" + "\n".join(failed)
        else:
            case.output = "no pluginlib error for %s's classes in rviz's log\n" % PACKAGE
    finally:
        procs.stop()
        if any(c.failure for c in cases):
            keep = True
        if keep:
            print("kept", work)
        else:
            shutil.rmtree(work, ignore_errors=True)




def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--junit", required=True)
    parser.add_argument("--build-dir")
    parser.add_argument("--write-doc", action="store_true",
                        help="copy the screenshot to doc/rviz.png in the source tree")
    parser.add_argument("--blank", action="store_true",
                        help="rviz without the stations' descriptions (the blank reference)")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folder")
    args = parser.parse_args()
    cases = []
    t0 = time.time()
    try:
        build_dir = args.build_dir or find_build_dir(args.junit)
        run(build_dir, cases, args)
        if not args.blank:
            run(build_dir, cases, args, mode=3)
    except Exception as e:  # reported as a failure of the running case
        if not cases:
            cases.append(Case("xvfb_master_and_tf_start"))
        cases[-1].failure = "%s: %s" % (type(e).__name__, e)
    write_junit(args.junit, "rviz_screenshot", cases)
    for c in cases:
        print("%s: %s" % (c.name, "FAILED\n" + c.failure if c.failure else "ok"))
    print("%.1f s" % (time.time() - t0))
    return 1 if any(c.failure for c in cases) else 0


if __name__ == "__main__":
    sys.exit(main())
