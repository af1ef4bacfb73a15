#!/usr/bin/python3
"""Checks the URDFs that scripts/make_urdf.py generates.

Runs the generator into a temporary folder, runs check_urdf (liburdfdom-tools) on every file,
and checks names, limits, hands, station geometry, inertias and the arm's kinematics against
the modified DH table of the Panda (the published facts, written out below so that the check
does not read our own transcription).

    /usr/bin/python3 test/scripts/test_urdf.py [--junit FILE]

Writes a JUnit XML result to FILE and exits non-zero when a test fails.
"""

import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest
import xml.etree.ElementTree as ET
from xml.sax.saxutils import escape, quoteattr

import numpy as np
import yaml

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
GENERATOR = os.path.join(ROOT, "scripts", "make_urdf.py")
PYTHON = "/usr/bin/python3"

# Franka Emika Panda, published facts (FCI documentation; franka_ros joint_limits.yaml).
# Craig (modified) DH: frame i from frame i-1 by Rx(alpha) Tx(a) Rz(theta) Tz(d).
PANDA_MDH = [  # a [m], d [m], alpha [rad]
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
]
PANDA_FLANGE_D = 0.107  # [m], fixed
PANDA_Q_MIN = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]  # [rad]
PANDA_Q_MAX = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]  # [rad]
PANDA_VELOCITY = [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100]  # [rad/s]
PANDA_TORQUE = [87, 87, 87, 87, 12, 12, 12]  # [Nm]

SVH_CHANNELS = ["thumb_flexion", "thumb_opposition", "index_distal", "index_proximal",
                "middle_distal", "middle_proximal", "ring", "pinky", "finger_spread"]
SIH_CHANNELS = ["thumb_flexion", "thumb_opposition", "index", "middle", "ring_pinky"]
SIDES = ("left", "right")
FILES = ["panda_arm.urdf", "avatar.urdf", "operator.urdf", "operator_initial.urdf",
         "operator_optimised.urdf"]
MIRROR_SIGNS = np.array([-1, 1, -1, 1, -1, 1, -1], dtype=float)


# ------------------------------------------------------------------------------ kinematics
def rot_x(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=float)


def rot_y(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=float)


def rot_z(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=float)


def transform(rotation, translation):
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def rpy_matrix(rpy):
    return rot_z(rpy[2]) @ rot_y(rpy[1]) @ rot_x(rpy[0])


def axis_angle(axis, angle):
    a = np.asarray(axis, dtype=float)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def mdh_fk(q):
    """Flange pose in link0 from the modified DH table, and every joint frame."""
    t = np.eye(4)
    frames = []
    for (a, d, alpha), theta in zip(PANDA_MDH, q):
        t = t @ transform(rot_x(alpha), [0, 0, 0]) @ transform(np.eye(3), [a, 0, 0]) @ \
            transform(rot_z(theta), [0, 0, 0]) @ transform(np.eye(3), [0, 0, d])
        frames.append(t.copy())
    flange = t @ transform(np.eye(3), [0, 0, PANDA_FLANGE_D])
    return frames, flange


def floats(text, default="0 0 0"):
    return [float(v) for v in (text if text is not None else default).split()]


class Urdf:
    """The parts of a URDF the checks need, with forward kinematics by composing origins."""

    def __init__(self, path):
        self.path = path
        self.root = ET.parse(path).getroot()
        self.links = {l.get("name"): l for l in self.root.findall("link")}
        self.joints = {}
        self.joint_of_child = {}
        for j in self.root.findall("joint"):
            origin = j.find("origin")
            axis = j.find("axis")
            limit = j.find("limit")
            mimic = j.find("mimic")
            info = {
                "name": j.get("name"), "type": j.get("type"),
                "parent": j.find("parent").get("link"), "child": j.find("child").get("link"),
                "xyz": floats(origin.get("xyz") if origin is not None else None),
                "rpy": floats(origin.get("rpy") if origin is not None else None),
                "axis": floats(axis.get("xyz"), "1 0 0") if axis is not None else [1, 0, 0],
                "limit": None if limit is None else {k: float(limit.get(k, "nan")) for k in
                                                     ("lower", "upper", "effort", "velocity")},
                "mimic": None if mimic is None else {
                    "joint": mimic.get("joint"),
                    "multiplier": float(mimic.get("multiplier", "1")),
                    "offset": float(mimic.get("offset", "0"))},
            }
            self.joints[info["name"]] = info
            self.joint_of_child[info["child"]] = info

    def chain(self, base, tip):
        out = []
        link = tip
        while link != base:
            if link not in self.joint_of_child:
                raise AssertionError("%s: no chain from %s to %s" % (self.path, base, tip))
            j = self.joint_of_child[link]
            out.append(j)
            link = j["parent"]
        return list(reversed(out))

    def pose(self, base, tip, q=None):
        """Pose of tip in base; q maps joint name -> position (default 0)."""
        q = q or {}
        t = np.eye(4)
        for j in self.chain(base, tip):
            t = t @ transform(rpy_matrix(j["rpy"]), j["xyz"])
            if j["type"] in ("revolute", "continuous"):
                t = t @ transform(axis_angle(j["axis"], q.get(j["name"], 0.0)), [0, 0, 0])
        return t

    def inertials(self):
        out = {}
        for name, l in self.links.items():
            i = l.find("inertial")
            if i is None:
                continue
            m = float(i.find("mass").get("value"))
            t = i.find("inertia")
            v = {k: float(t.get(k)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
            tensor = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                               [v["ixz"], v["iyz"], v["izz"]]])
            out[name] = (m, tensor)
        return out


def load_yaml(relpath):
    with open(os.path.join(ROOT, relpath)) as f:
        return yaml.safe_load(f)


# ---------------------------------------------------------------------------- the fixture
class Generated:
    tmp = None
    urdfs = {}

    @classmethod
    def setup(cls):
        if cls.tmp is not None:
            return
        cls.tmp = tempfile.mkdtemp(prefix="test_urdf_")
        out = os.path.join(cls.tmp, "urdf")
        run = subprocess.run([PYTHON, GENERATOR, "--all", "--output-dir", out],
                             capture_output=True, text=True)
        if run.returncode != 0:
            raise AssertionError("make_urdf.py --all failed: %s" % run.stderr)
        cls.dir = out
        cls.urdfs = {f: Urdf(os.path.join(out, f)) for f in FILES}

    @classmethod
    def teardown(cls):
        if cls.tmp is not None:
            shutil.rmtree(cls.tmp, ignore_errors=True)
            cls.tmp = None


class UrdfTestCase(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        Generated.setup()
        cls.g = Generated

    def station_prefixes(self):
        return [(f, f.split(".")[0].split("_")[0]) for f in FILES if f != "panda_arm.urdf"]


# ---------------------------------------------------------------------------------- tests
class GeneratorOutput(UrdfTestCase):
    def test_all_writes_every_description(self):
        self.assertEqual(sorted(os.listdir(self.g.dir)), sorted(FILES))

    def test_check_urdf_accepts_every_description(self):
        for f in FILES:
            run = subprocess.run(["check_urdf", os.path.join(self.g.dir, f)],
                                 capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, "%s: %s%s" % (f, run.stdout, run.stderr))
            self.assertIn("Successfully Parsed XML", run.stdout, f)

    def test_station_on_stdout_equals_the_written_file(self):
        for args, f in ((["--station", "avatar"], "avatar.urdf"),
                        (["--station", "operator"], "operator.urdf"),
                        (["--station", "operator", "--mount", "initial"], "operator_initial.urdf"),
                        (["--station", "operator", "--mount", "optimised"],
                         "operator_optimised.urdf")):
            run = subprocess.run([PYTHON, GENERATOR] + args, capture_output=True, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            with open(os.path.join(self.g.dir, f)) as fh:
                self.assertEqual(run.stdout, fh.read(), " ".join(args))

    def test_operator_default_is_the_preset_named_in_the_station_file(self):
        preset = load_yaml("config/stations/operator.yaml")["default_mount"]
        with open(os.path.join(self.g.dir, "operator.urdf")) as a, \
                open(os.path.join(self.g.dir, "operator_%s.urdf" % preset)) as b:
            self.assertEqual(a.read(), b.read())

    def test_mount_override_places_left_link0_and_mirrors_the_right(self):
        pose = [0.05, 0.40, 0.20, -1.2, 0.3, 0.4]
        run = subprocess.run([PYTHON, GENERATOR, "--station", "operator", "--mount-override",
                              ",".join(str(v) for v in pose)], capture_output=True, text=True)
        self.assertEqual(run.returncode, 0, run.stderr)
        path = os.path.join(self.g.tmp, "override.urdf")
        with open(path, "w") as f:
            f.write(run.stdout)
        u = Urdf(path)
        left = u.pose("operator/torso", "operator/left/link0")
        np.testing.assert_allclose(left[:3, 3], pose[:3], atol=1e-12)
        np.testing.assert_allclose(left[:3, :3], rpy_matrix(pose[3:]), atol=1e-12)
        right = u.pose("operator/torso", "operator/right/link0")
        m = np.diag([1.0, -1.0, 1.0])
        np.testing.assert_allclose(right[:3, 3], m @ left[:3, 3], atol=1e-12)
        np.testing.assert_allclose(right[:3, :3], m @ left[:3, :3] @ m, atol=1e-12)

    def test_bad_value_error_names_file_and_key(self):
        tree = os.path.join(self.g.tmp, "broken")
        for sub in ("urdf", "config/hands", "config/stations", "scripts"):
            shutil.copytree(os.path.join(ROOT, sub), os.path.join(tree, sub))
        cases = [
            ("urdf/panda_arm.yaml", "velocity: [2.1750, 2.1750, 2.1750,",
             "velocity: [2.1750, 2.1750, -2.1750,", "limits.velocity[2]"),
            ("urdf/panda_arm.yaml", "mass: 3.228604", "mass: -3.228604", "inertial.link3.mass"),
            ("urdf/panda_arm.yaml", "ixx: 0.037242", "ixx: 0.37242", "inertial.link3.inertia"),
            ("config/hands/svh.yaml", "multiplier: 1.01511", "multiplier: one",
             "channels.thumb_flexion.coupled[0].multiplier"),
            ("config/stations/avatar.yaml", "end_effector: svh", "end_effector: sih",
             "arms.right.end_effector"),
            ("urdf/end_effectors.yaml", "mass: 0.347", "mass: 0.0", "ft_sensor.mass"),
            ("config/stations/avatar.yaml", "-2.5228, -1.5997", "-2.5228, -3.5",
             "arms.left.home[4]"),
            ("config/stations/operator.yaml", "home: [0.7796, 0.3135, 0.4368, -2.6226, -1.8945",
             "home: [0.7796, 0.3135, 0.4368, -2.6226, -1.8", "arms.right.home[4]"),
        ]
        for relpath, old, new, key in cases:
            path = os.path.join(tree, relpath)
            with open(os.path.join(ROOT, relpath)) as f:
                original = f.read()
            self.assertIn(old, original, relpath)
            with open(path, "w") as f:
                f.write(original.replace(old, new, 1))
            run = subprocess.run([PYTHON, os.path.join(tree, "scripts", "make_urdf.py"), "--all",
                                  "--output-dir", os.path.join(tree, "out")],
                                 capture_output=True, text=True)
            with open(path, "w") as f:
                f.write(original)
            self.assertNotEqual(run.returncode, 0, key)
            self.assertIn(relpath, run.stderr, key)
            self.assertIn(key, run.stderr, run.stderr)


class Names(UrdfTestCase):
    def expect_arm(self, u, p):
        for i in range(9):
            self.assertIn("%slink%d" % (p, i), u.links, u.path)
        for name in ("ft_sensor", "hand"):
            self.assertIn(p + name, u.links, u.path)
        for i in range(1, 8):
            j = u.joints["%sjoint%d" % (p, i)]
            self.assertEqual(j["type"], "revolute")
            self.assertEqual(j["parent"], "%slink%d" % (p, i - 1))
            self.assertEqual(j["child"], "%slink%d" % (p, i))
            self.assertEqual(j["axis"], [0.0, 0.0, 1.0])
        # the serial chain link0 -> hand passes the flange and the sensor
        chain = [j["child"] for j in u.chain(p + "link0", p + "hand")]
        self.assertIn(p + "link8", chain)
        self.assertIn(p + "ft_sensor", chain)
        self.assertEqual(sum(1 for j in u.chain(p + "link0", p + "hand")
                             if j["type"] != "fixed"), 7)

    def test_bare_arm_has_unprefixed_names_and_root_link0(self):
        u = self.g.urdfs["panda_arm.urdf"]
        self.expect_arm(u, "")
        roots = set(u.links) - set(u.joint_of_child)
        self.assertEqual(roots, {"link0"})

    def test_stations_prefix_every_link_and_joint(self):
        for f, s in self.station_prefixes():
            u = self.g.urdfs[f]
            roots = set(u.links) - set(u.joint_of_child)
            self.assertEqual(roots, {"%s/world" % s}, f)
            self.assertIn("%s/torso" % s, u.links)
            self.assertEqual(u.joint_of_child["%s/torso" % s]["parent"], "%s/world" % s)
            for side in SIDES:
                p = "%s/%s/" % (s, side)
                self.expect_arm(u, p)
                self.assertEqual(u.joint_of_child[p + "link0"]["parent"], "%s/torso" % s)
            for name in list(u.links) + list(u.joints):
                self.assertTrue(name.startswith(s + "/"), "%s: %s" % (f, name))

    def test_arm_limits_are_the_published_ones(self):
        for f in FILES:
            u = self.g.urdfs[f]
            prefixes = [""] if f == "panda_arm.urdf" else \
                ["%s/%s/" % (f.split(".")[0].split("_")[0], s) for s in SIDES]
            for p in prefixes:
                for i in range(7):
                    lim = u.joints["%sjoint%d" % (p, i + 1)]["limit"]
                    self.assertAlmostEqual(lim["lower"], PANDA_Q_MIN[i], places=12)
                    self.assertAlmostEqual(lim["upper"], PANDA_Q_MAX[i], places=12)
                    self.assertAlmostEqual(lim["velocity"], PANDA_VELOCITY[i], places=12)
                    self.assertAlmostEqual(lim["effort"], PANDA_TORQUE[i], places=12)


class Hands(UrdfTestCase):
    def hand_joints(self, u, prefix):
        return {n: j for n, j in u.joints.items() if n.startswith(prefix) and
                j["type"] != "fixed"}

    def check_hand(self, prefix, config, channels, total, actuated):
        u = self.g.urdfs["avatar.urdf"]
        joints = self.hand_joints(u, prefix)
        self.assertEqual(len(joints), total)
        free = {n for n, j in joints.items() if j["mimic"] is None}
        self.assertEqual(len(free), actuated)
        side_prefix = prefix.rsplit("/", 2)[0] + "/"
        cfg = load_yaml(config)
        self.assertEqual(list(cfg["channels"]), channels)
        self.assertEqual({side_prefix + c["joint"] for c in cfg["channels"].values()}, free)
        # each actuated joint is named after its channel: <station>/<side>/<hand>/<channel>
        self.assertEqual({prefix + c for c in channels}, free)
        for name, c in cfg["channels"].items():
            j = joints[side_prefix + c["joint"]]
            self.assertAlmostEqual(j["limit"]["lower"], c["limits"][0], places=12)
            self.assertAlmostEqual(j["limit"]["upper"], c["limits"][1], places=12)
            for f in c["fingers"]:
                self.assertIn(f, ("thumb", "index", "middle", "ring", "pinky"), name)
            for m in c["coupled"]:
                mj = joints[side_prefix + m["joint"]]
                self.assertEqual(mj["mimic"]["joint"], side_prefix + c["joint"])
                self.assertAlmostEqual(mj["mimic"]["multiplier"], m["multiplier"], places=12)
                self.assertAlmostEqual(mj["mimic"]["offset"], m["offset"], places=12)
                ends = sorted(m["multiplier"] * v + m["offset"] for v in c["limits"])
                self.assertAlmostEqual(mj["limit"]["lower"], ends[0], places=12)
                self.assertAlmostEqual(mj["limit"]["upper"], ends[1], places=12)
        for n, j in joints.items():
            if j["mimic"] is not None:
                self.assertIn(j["mimic"]["joint"], free, n)
        return u, cfg

    def test_svh_has_20_joints_9_actuated(self):
        self.check_hand("avatar/right/svh/", "config/hands/svh.yaml", SVH_CHANNELS, 20, 9)

    def test_sih_has_5_actuated_joints_and_mimics(self):
        self.check_hand("avatar/left/sih/", "config/hands/sih.yaml", SIH_CHANNELS, 11, 5)

    def closed(self, u, side_prefix, cfg, fraction):
        q = {}
        for c in cfg["channels"].values():
            v = c["limits"][0] + fraction * (c["limits"][1] - c["limits"][0])
            q[side_prefix + c["joint"]] = v
            for m in c["coupled"]:
                q[side_prefix + m["joint"]] = m["multiplier"] * v + m["offset"]
        return q

    def tip_in_hand(self, u, side_prefix, link, length, q):
        hand = u.pose(side_prefix + "ft_sensor", side_prefix + "hand")
        tip = u.pose(side_prefix + "ft_sensor", link, q) @ np.array([length, 0, 0, 1.0])
        return (np.linalg.inv(hand) @ tip)[:3]

    def test_hand_frame_x_points_to_the_finger_tips_and_z_is_the_grasp_side(self):
        ee = load_yaml("urdf/end_effectors.yaml")["end_effectors"]
        for side, hand, thumb_sign in (("right", "svh", -1.0), ("left", "sih", 1.0)):
            u = self.g.urdfs["avatar.urdf"]
            sp = "avatar/%s/" % side
            cfg = load_yaml("config/hands/%s.yaml" % hand)
            links = ee[hand]["links"]
            last = sorted(n for n in links if n.startswith("middle_phalanx"))[-1]
            length = links[last]["shapes"][0]["phalanx"]["length"]
            open_tip = self.tip_in_hand(u, sp, "%s%s/%s" % (sp, hand, last), length, {})
            self.assertGreater(open_tip[0], 0.08, hand)  # along x, well beyond the palm
            self.assertLess(abs(open_tip[1]), 0.02, hand)
            self.assertLess(abs(open_tip[2]), 0.01, hand)
            closed_tip = self.tip_in_hand(u, sp, "%s%s/%s" % (sp, hand, last), length,
                                          self.closed(u, sp, cfg, 1.0))
            self.assertGreater(closed_tip[2], 0.03, hand)  # closing moves toward +z
            thumb = self.tip_in_hand(u, sp, "%s%s/thumb_base" % (sp, hand), 0.0, {})
            self.assertGreater(thumb_sign * thumb[1], 0.01, hand)  # thumb side: -y right, +y left

    def test_operator_hand_frame_is_inside_the_glove_beyond_the_sensor(self):
        u = self.g.urdfs["operator.urdf"]
        for side in SIDES:
            p = "operator/%s/" % side
            t = u.pose(p + "ft_sensor", p + "hand")
            np.testing.assert_allclose(t[:3, 2], [0, 0, 1], atol=1e-12)  # palm normal
            self.assertGreater(t[2, 3], 0.05)


class Stations(UrdfTestCase):
    def test_avatar_shoulders_at_1_10_m_and_under_0_90_m_apart(self):
        u = self.g.urdfs["avatar.urdf"]
        torso = u.pose("avatar/world", "avatar/torso")
        self.assertAlmostEqual(torso[2, 3], 1.10, delta=1e-3)
        p = {s: u.pose("avatar/world", "avatar/%s/link0" % s)[:3, 3] for s in SIDES}
        for s in SIDES:
            self.assertAlmostEqual(p[s][2], 1.10, delta=1e-3, msg=s)
        self.assertLess(np.linalg.norm(p["left"] - p["right"]), 0.90)
        self.assertGreater(p["left"][1], 0.0)
        self.assertLess(p["right"][1], 0.0)
        np.testing.assert_allclose(torso[:3, 3], (p["left"] + p["right"]) / 2, atol=1e-9)

    def test_avatar_hands_right_svh_left_sih(self):
        u = self.g.urdfs["avatar.urdf"]
        self.assertIn("avatar/right/svh/base", u.links)
        self.assertIn("avatar/left/sih/base", u.links)

    def test_right_arm_mirrors_the_left_at_home(self):
        m = np.diag([1.0, -1.0, 1.0, 1.0])
        for f, s, cfg in (("avatar.urdf", "avatar", load_yaml("config/stations/avatar.yaml")),
                          ("operator_initial.urdf", "operator",
                           load_yaml("config/stations/operator.yaml"))):
            u = self.g.urdfs[f]
            homes = self.homes(cfg)
            np.testing.assert_allclose(homes["right"], MIRROR_SIGNS * homes["left"], atol=1e-12)
            q = {}
            for side in SIDES:
                for i in range(7):
                    q["%s/%s/joint%d" % (s, side, i + 1)] = homes[side][i]
            for frame in ("link0", "link4", "link8", "ft_sensor", "hand"):
                left = u.pose("%s/torso" % s, "%s/left/%s" % (s, frame), q)
                right = u.pose("%s/torso" % s, "%s/right/%s" % (s, frame), q)
                np.testing.assert_allclose(right[:3, 3], (m @ left)[:3, 3], atol=1e-9)
            # the common hand frame mirrors too: x and z are mirror images, y = z cross x
            left = u.pose("%s/torso" % s, "%s/left/hand" % s, q)
            right = u.pose("%s/torso" % s, "%s/right/hand" % s, q)
            for col in (0, 2):
                np.testing.assert_allclose(right[:3, col], m[:3, :3] @ left[:3, col], atol=1e-9)

    def homes(self, cfg):
        if "mounts" in cfg:
            preset = cfg["mounts"]["initial"]
            return {s: np.array(preset[s]["home"], dtype=float) for s in SIDES}
        return {s: np.array(cfg["arms"][s]["home"], dtype=float) for s in SIDES}

    def test_home_configurations_keep_away_from_joint_limits(self):
        lo, hi = np.array(PANDA_Q_MIN), np.array(PANDA_Q_MAX)
        for f in ("avatar.yaml", "operator.yaml"):
            cfg = load_yaml("config/stations/" + f)
            sets = [self.homes(cfg)]
            if "mounts" in cfg:
                sets = [{s: np.array(p[s]["home"]) for s in SIDES} for p in
                        cfg["mounts"].values()]
            for homes in sets:
                for side, q in homes.items():
                    margin = np.minimum(q - lo, hi - q) / (hi - lo)
                    self.assertGreater(margin.min(), 0.05, "%s %s: %s" % (f, side, margin))

    def test_avatar_home_puts_the_hands_in_front_of_the_torso(self):
        u = self.g.urdfs["avatar.urdf"]
        cfg = load_yaml("config/stations/avatar.yaml")
        q = {}
        for side in SIDES:
            for i in range(7):
                q["avatar/%s/joint%d" % (side, i + 1)] = cfg["arms"][side]["home"][i]
        for side, sign in (("left", 1.0), ("right", -1.0)):
            hand = u.pose("avatar/torso", "avatar/%s/hand" % side, q)[:3, 3]
            elbow = u.pose("avatar/torso", "avatar/%s/link4" % side, q)[:3, 3]
            self.assertTrue(0.25 < hand[0] < 0.55, hand)
            self.assertTrue(-0.40 < hand[2] < 0.0, hand)
            self.assertTrue(0.0 < sign * hand[1] < 0.35, hand)
            self.assertGreater(sign * elbow[1], sign * hand[1], "elbow outside the hand")

    def test_operator_home_of_every_preset_puts_the_hand_at_the_home_hand_pose(self):
        cfg = load_yaml("config/stations/operator.yaml")
        for preset in cfg["mounts"]:
            u = self.g.urdfs["operator_%s.urdf" % preset]
            for side in SIDES:
                home = cfg["mounts"][preset][side]["home"]
                q = {"operator/%s/joint%d" % (side, i + 1): home[i] for i in range(7)}
                got = u.pose("operator/torso", "operator/%s/hand" % side, q)
                want = cfg["home_hand"][side]
                np.testing.assert_allclose(got[:3, 3], want["xyz"], atol=1e-3,
                                           err_msg="%s %s" % (preset, side))
                np.testing.assert_allclose(got[:3, :3], rpy_matrix(want["rpy"]), atol=1e-3,
                                           err_msg="%s %s" % (preset, side))

    def test_table_is_in_front_below_the_shoulders(self):
        cfg = load_yaml("config/stations/avatar.yaml")
        centre = cfg["table"]["top_centre"]
        self.assertGreater(centre[0], 0.3)
        self.assertLess(centre[2], cfg["torso"]["xyz"][2] - 0.2)


class Inertials(UrdfTestCase):
    def test_every_inertia_is_positive_definite_and_physical(self):
        for f in FILES:
            for name, (m, tensor) in self.g.urdfs[f].inertials().items():
                self.assertGreater(m, 0.0, "%s %s" % (f, name))
                np.testing.assert_allclose(tensor, tensor.T, atol=0)
                ev = np.linalg.eigvalsh(tensor)
                self.assertGreater(ev.min(), 0.0, "%s %s: %s" % (f, name, ev))
                for k in range(3):
                    others = sum(ev) - ev[k]
                    self.assertLessEqual(ev[k], others * (1 + 1e-9), "%s %s: %s" %
                                         (f, name, ev))

    def test_end_effector_masses(self):
        u = self.g.urdfs["avatar.urdf"]
        inertials = u.inertials()

        def subtree_mass(prefix):
            return sum(m for n, (m, _) in inertials.items() if n.startswith(prefix))
        self.assertAlmostEqual(subtree_mass("avatar/right/svh/"), 1.3, delta=0.05)
        self.assertAlmostEqual(subtree_mass("avatar/left/sih/"), 1.0, delta=0.05)
        self.assertAlmostEqual(inertials["avatar/left/ft_sensor"][0], 0.347, places=6)
        op = self.g.urdfs["operator.urdf"].inertials()
        self.assertAlmostEqual(sum(m for n, (m, _) in op.items()
                                   if n.startswith("operator/left/glove/")), 0.3, delta=0.05)

    def test_arm_masses_are_the_identified_ones(self):
        masses = [4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522]
        inertials = self.g.urdfs["panda_arm.urdf"].inertials()
        for i, m in enumerate(masses):
            self.assertAlmostEqual(inertials["link%d" % (i + 1)][0], m, places=9)


class Kinematics(UrdfTestCase):
    def test_bare_arm_fk_equals_modified_dh_at_1000_configurations(self):
        u = self.g.urdfs["panda_arm.urdf"]
        rng = np.random.default_rng(20190901)
        lo, hi = np.array(PANDA_Q_MIN), np.array(PANDA_Q_MAX)
        q = lo + (hi - lo) * rng.random((1000, 7))
        # URDF: compose the joint origins (rotation about the joint axis) along link0 -> link8
        urdf = np.broadcast_to(np.eye(4), (len(q), 4, 4)).copy()
        urdf_frames = {}
        for j in u.chain("link0", "link8"):
            urdf = urdf @ transform(rpy_matrix(j["rpy"]), j["xyz"])
            if j["type"] == "revolute":
                k = int(j["name"][len("joint"):]) - 1
                urdf = urdf @ np.array([transform(axis_angle(j["axis"], v), [0, 0, 0])
                                        for v in q[:, k]])
            urdf_frames[j["child"]] = urdf.copy()
        worst = 0.0
        for n in range(len(q)):
            frames, flange = mdh_fk(q[n])
            for i in range(7):
                worst = max(worst, np.abs(urdf_frames["link%d" % (i + 1)][n] - frames[i]).max())
            worst = max(worst, np.abs(urdf_frames["link8"][n] - flange).max())
        self.assertLess(worst, 1e-9)

    def test_station_arms_are_the_bare_arm_behind_their_mount(self):
        bare = self.g.urdfs["panda_arm.urdf"]
        rng = np.random.default_rng(7)
        lo, hi = np.array(PANDA_Q_MIN), np.array(PANDA_Q_MAX)
        for f, s in self.station_prefixes():
            u = self.g.urdfs[f]
            for side in SIDES:
                p = "%s/%s/" % (s, side)
                q = lo + (hi - lo) * rng.random(7)
                a = u.pose(p + "link0", p + "ft_sensor",
                           {"%sjoint%d" % (p, i + 1): q[i] for i in range(7)})
                b = bare.pose("link0", "ft_sensor", {"joint%d" % (i + 1): q[i] for i in range(7)})
                np.testing.assert_allclose(a, b, atol=1e-12)


# ---------------------------------------------------------------------------- JUnit output
class RecordingResult(unittest.TextTestResult):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.records = []
        self._start = {}

    def startTest(self, test):
        self._start[test.id()] = time.perf_counter()
        super().startTest(test)

    def _record(self, test, kind, text=""):
        elapsed = time.perf_counter() - self._start.get(test.id(), time.perf_counter())
        self.records.append((test.id(), kind, text, elapsed))

    def addSuccess(self, test):
        super().addSuccess(test)
        self._record(test, "ok")

    def addFailure(self, test, err):
        super().addFailure(test, err)
        self._record(test, "failure", self._exc_info_to_string(err, test))

    def addError(self, test, err):
        super().addError(test, err)
        self._record(test, "error", self._exc_info_to_string(err, test))

    def addSkip(self, test, reason):
        super().addSkip(test, reason)
        self._record(test, "skipped", reason)


def write_junit(path, records, total_time):
    failures = sum(1 for r in records if r[1] == "failure")
    errors = sum(1 for r in records if r[1] == "error")
    skipped = sum(1 for r in records if r[1] == "skipped")
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<testsuite name="test_urdf" tests="%d" failures="%d" errors="%d" skipped="%d" '
             'time="%.3f">' % (len(records), failures, errors, skipped, total_time)]
    for test_id, kind, text, elapsed in records:
        parts = test_id.split(".")
        classname, name = ".".join(parts[:-1]), parts[-1]
        lines.append('  <testcase classname=%s name=%s time="%.3f">' %
                     (quoteattr(classname), quoteattr(name), elapsed))
        if kind in ("failure", "error"):
            first = text.strip().splitlines()[-1] if text.strip() else kind
            lines.append('    <%s message=%s>%s</%s>' % (kind, quoteattr(first), escape(text),
                                                         kind))
        elif kind == "skipped":
            lines.append('    <skipped message=%s/>' % quoteattr(text))
        lines.append('  </testcase>')
    lines.append('</testsuite>')
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def main(argv):
    junit = None
    rest = [argv[0]]
    i = 1
    while i < len(argv):
        if argv[i] == "--junit" and i + 1 < len(argv):
            junit = argv[i + 1]
            i += 2
        elif argv[i].startswith("--junit="):
            junit = argv[i].split("=", 1)[1]
            i += 1
        else:
            rest.append(argv[i])
            i += 1
    loader = unittest.TestLoader()
    names = rest[1:]
    suite = loader.loadTestsFromNames(names, sys.modules[__name__]) if names else \
        loader.loadTestsFromModule(sys.modules[__name__])
    runner = unittest.TextTestRunner(resultclass=RecordingResult, verbosity=2)
    start = time.perf_counter()
    try:
        result = runner.run(suite)
    finally:
        Generated.teardown()
    if junit:
        write_junit(junit, result.records, time.perf_counter() - start)
    return 0 if result.wasSuccessful() and result.testsRun > 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
