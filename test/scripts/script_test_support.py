"""What the script tests share: their JUnit XML (catkin_test_results reads it: one testsuite of
cases, each with a name, a duration, an optional failure text and captured output), the build
folder above the result file, and a free port for a test's own ROS master."""
import os
import socket
import xml.etree.ElementTree as ET


def find_build_dir(junit_path):
    d = os.path.dirname(os.path.abspath(junit_path))
    while d != "/":
        if os.path.exists(os.path.join(d, "CMakeCache.txt")):
            return d
        d = os.path.dirname(d)
    raise RuntimeError("no CMakeCache.txt above %s: pass --build-dir" % junit_path)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def write_junit(path, suite_name, cases):
    """cases: objects with name, seconds, failure (text or empty) and output (text or empty)."""
    suite = ET.Element("testsuite", name=suite_name, tests=str(len(cases)),
                       failures=str(sum(1 for c in cases if c.failure)), errors="0")
    for c in cases:
        tc = ET.SubElement(suite, "testcase", classname=suite_name, name=c.name,
                           time="%.2f" % c.seconds)
        if c.failure:
            ET.SubElement(tc, "failure", message=c.failure.splitlines()[0][:200]).text = c.failure
        if c.output:
            ET.SubElement(tc, "system-out").text = c.output
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    ET.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)
