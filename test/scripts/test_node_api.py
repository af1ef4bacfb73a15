#!/usr/bin/python3
"""The node API page lists the parameters the nodelets read, and only those (doc/nodes.md).

The nodelets read their parameters through three doors, each called with the key's text:
nodelets/params.h (readOptional, readRequired, on a ros::NodeHandle), the station layer's
loaders (readOptional, readChecked, ... on a ParameterSource, whose ROS implementation is
nodelets/ros_parameter_source.h) and the dynamic_reconfigure servers (cfg/*.cfg, gen.add).
This test reads the sources, not a running system:
  - every key written whole as a string literal at one of those calls must be on the page (as
    written, or matching a row whose `<side>`-like parts stand for any text and whose `{a,b}`
    parts for each alternative);
  - every row of the page's parameter tables (the shared table and each nodelet's
    "### Parameters") must be composable from the string literals of the sources that read
    parameters, in order, with `<...>` parts taken by any text: a key renamed or removed in the
    code leaves its row uncomposable. Keys built from parts ("link_" + "delay_ms", the thread
    roles' table) are found so.
The namespace prefix (`~`, private) is not compared, nor which nodelet's table a key is on.
A self-check runs the same rules on a small made-up page and source, where each must fire.

    /usr/bin/python3 test/scripts/test_node_api.py --junit FILE
"""
import glob
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_test_support import run_cases, script_arguments  # noqa: E402

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
PAGE = os.path.join(ROOT, "doc", "nodes.md")
SOURCES = ["nodelets/*.cpp", "nodelets/*.h", "include/avatar_telemanip/nodelets/*.h",
           "station/*.cpp", "include/avatar_telemanip/station/*.h", "cfg/*.cfg"]
# The calls that read a parameter, the key's text as their second argument (a handle or a
# source first), or gen.add's first.
READ_CALL = re.compile(r'\b(?:readOptional|readRequired|readChecked\w*|readVector\w*)\(\s*'
                       r'[A-Za-z_][\w.\->*()]*\s*,\s*"([^"]+)"')
GEN_ADD = re.compile(r'\bgen\.add\(\s*"([^"]+)"')
LITERAL = re.compile(r'"((?:[^"\\\n]|\\.)*)"')
# Literals a key is built from: key-like text of three characters or more ("link_", "min").
KEY_PART = re.compile(r"^[A-Za-z0-9_/.]{3,}$")


def page_parameters(text):
    """[(section title, key)] of the shared table and each nodelet's Parameters table."""
    rows = []
    for section in re.split(r"\n## ", text)[1:]:
        title = section.split("\n", 1)[0]
        if title.startswith("Shared"):
            body = section
        else:
            start = section.find("### Parameters")
            if start < 0:
                continue
            end = section.find("\n### ", start + 1)
            body = section[start:end if end > 0 else len(section)]
        rows += [(title.split(" (")[0], k) for k in re.findall(r"^\| `([^`]+)` \|", body, re.M)]
    return rows


def expand(key):
    """A row's key with each {a,b} alternative spelled out."""
    m = re.search(r"\{([^}]*)\}", key)
    if not m:
        return [key]
    return [e for alt in m.group(1).split(",")
            for e in expand(key[:m.start()] + alt.strip() + key[m.end():])]


def row_pattern(key):
    """A regex for the code keys a row stands for (`<x>`: any text but '/')."""
    parts = re.split(r"(<[^>]+>)", key)
    return re.compile("^" + "".join("[^/]+" if p.startswith("<") else re.escape(p)
                                    for p in parts) + "$")


def composable(key, literals):
    """Whether each text part of key (between its `<x>` parts, which stand where a variable was
    concatenated) is a concatenation of literals."""
    for piece in (p for p in re.split(r"<[^>]+>", key) if p):
        reachable, frontier, done = {0}, [0], False
        while frontier and not done:
            i = frontier.pop()
            done = i == len(piece)
            for lit in literals:
                if piece.startswith(lit, i) and i + len(lit) not in reachable:
                    reachable.add(i + len(lit))
                    frontier.append(i + len(lit))
        if not done and len(piece) not in reachable:
            return False
    return True


def check(page_text, sources):
    """Problems (strings): code keys not on the page, page rows the code cannot compose."""
    rows = page_parameters(page_text)
    patterns = [(row, row_pattern(e.lstrip("~"))) for row in rows for e in expand(row[1])]
    read_keys, literals = set(), set()
    for text in sources.values():
        read_keys.update(READ_CALL.findall(text))
        read_keys.update(GEN_ADD.findall(text))
        literals.update(lit for lit in LITERAL.findall(text) if KEY_PART.match(lit))
    problems = []
    for key in sorted(read_keys):
        if not any(p.match(key.lstrip("~")) for _, p in patterns):
            problems.append("read by the code, not on the node API page: '%s'" % key)
    for title, key in rows:
        for e in expand(key):
            if not composable(e.lstrip("~"), literals):
                problems.append("on the node API page (%s), read by no nodelet: '%s'"
                                % (title, key))
    return rows, read_keys, problems


def self_check(case):
    page = ("# x\n\n## Shared station parameters\n\n| parameter | type |\n|---|---|\n"
            "| `a/b` | int |\n\n## Thing (`pkg/Thing`)\n\n### Parameters\n"
            "| parameter | type |\n|---|---|\n| `~gone` | int |\n| `<side>/arm/{min,max}` | d |\n"
            "| `link_delay_ms` | d |\n")
    source = {"x.cpp": 'readOptional(nh, "a/b", v); readOptional(pnh, "unlisted", w);\n'
                       'std::string box = side + "/arm/"; readOptional(nh, box + "min", m);\n'
                       'readOptional(nh, box + "max", m); loadLink(source, "link_", p);\n'
                       'readOptional(source, prefix + "delay_ms", d);\n'}
    _, _, problems = check(page, source)
    expected = ["read by the code, not on the node API page: 'unlisted'",
                "on the node API page (Thing), read by no nodelet: '~gone'"]
    case.note("on a made-up page and source: %s" % problems)
    if sorted(problems) != sorted(expected):
        case.failure = "the check found %s, expected %s" % (problems, expected)


def check_package(case):
    files = sorted(f for pattern in SOURCES for f in glob.glob(os.path.join(ROOT, pattern)))
    sources = dict((f, open(f, encoding="utf-8").read()) for f in files)
    with open(PAGE, encoding="utf-8") as f:
        rows, read_keys, problems = check(f.read(), sources)
    case.note("%d parameter rows on doc/nodes.md; %d keys read whole in %d source files"
              % (len(rows), len(read_keys), len(files)))
    if len(rows) < 50 or len(read_keys) < 50:
        problems.append("too little found (%d rows, %d keys): the page's or the code's form "
                        "changed under this test" % (len(rows), len(read_keys)))
    if problems:
        case.failure = "\n".join(problems)


def main():
    junit, _ = script_arguments(__doc__, needs_build_dir=False)
    return run_cases(junit, "node_api",
                     [("the_check_fires_on_a_made_up_page", self_check),
                      ("the_node_api_page_lists_what_the_nodelets_read", check_package)])


if __name__ == "__main__":
    sys.exit(main())
