#!/usr/bin/python3
"""Starts rviz with the shipped configuration made for an operator mode (rviz.launch's
launch-prefix): rviz_mode.py --mode N -- RVIZ_COMMAND...

The shipped configuration (config/avatar_telemanip.rviz) is the one source; for mode 3 (the VR
controller replaces the operator's arms and gloves, so no operator arm runs and its frames never
come) the operator station's robot model and its F/T wrench displays are turned off, and an
InteractiveMarkers display on the VR controller's server (/operator/vr_controller/update) is
added, so the markers can be dragged. Modes 1 and 2 run rviz with the configuration as it is.
The derived file is written next to rviz's log (ROS_HOME, else ~/.ros) and replaces the -d
argument. --print writes the derived configuration to stdout instead of starting rviz.
"""
import argparse
import os
import sys

import yaml

VR_UPDATE_TOPIC = "/operator/vr_controller/update"


def derive(config, mode):
    """The configuration for `mode` (a dict of the .rviz YAML)."""
    if mode != 3:
        return config
    displays = config["Visualization Manager"]["Displays"]
    for d in displays:
        if d.get("Name", "").startswith("Operator station") or \
                d.get("Name", "").startswith("operator "):
            d["Enabled"] = False
    displays.append({
        "Class": "rviz/InteractiveMarkers",
        "Enable Transparency": True,
        "Enabled": True,
        "Name": "VR controller",
        "Show Axes": False,
        "Show Descriptions": True,
        "Show Visual Aids": False,
        "Update Topic": VR_UPDATE_TOPIC,
        "Value": True,
    })
    return config


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", type=int, choices=(1, 2, 3), required=True)
    parser.add_argument("--print", action="store_true", dest="print_only")
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if "-d" not in command or command.index("-d") + 1 >= len(command):
        sys.exit("rviz_mode.py: the rviz command has no -d CONFIG: %s" % command)
    i = command.index("-d") + 1
    with open(command[i]) as f:
        config = derive(yaml.safe_load(f), args.mode)
    if args.print_only:
        yaml.safe_dump(config, sys.stdout, sort_keys=False)
        return 0
    if args.mode != 3:
        os.execvp(command[0], command)
    home = os.environ.get("ROS_HOME", os.path.join(os.path.expanduser("~"), ".ros"))
    os.makedirs(home, exist_ok=True)
    derived = os.path.join(home, "avatar_telemanip_mode%d.rviz" % args.mode)
    with open(derived, "w") as f:
        f.write("# %s for operator mode %d (scripts/rviz_mode.py); do not edit\n"
                % (os.path.basename(command[i]), args.mode))
        yaml.safe_dump(config, f, sort_keys=False)
    command[i] = derived
    os.execvp(command[0], command)


if __name__ == "__main__":
    sys.exit(main())
