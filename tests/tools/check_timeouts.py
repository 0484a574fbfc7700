#!/usr/bin/env python3
"""
check_timeouts.py: every ctest TIMEOUT at least `factor` (default 3) times the test's
last measured time in a build tree (issue 16: margins for a loaded machine). Reads the
times ctest keeps (Testing/Temporary/CTestCostData.txt: name, runs, mean seconds) and
the timeouts (ctest --show-only=json-v1). Run it after `ctest --preset asan` on a quiet
machine; it is a tool, not a test (timings never go into tests).

    python3 tests/tools/check_timeouts.py build/asan [--factor 3]

Prints the tests nearest their limit and exits 1 when one is under the factor.
"""
import argparse
import json
import os
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--factor", type=float, default=3.0)
    a = ap.parse_args()
    cost = {}
    with open(os.path.join(a.build, "Testing", "Temporary", "CTestCostData.txt")) as f:
        for line in f:
            p = line.split()
            if len(p) == 3:
                cost[p[0]] = float(p[2])
    doc = json.loads(subprocess.run(["ctest", "--test-dir", a.build, "--show-only=json-v1"],
                                    check=True, capture_output=True, text=True).stdout)
    rows = []
    for t in doc["tests"]:
        timeout = 1500.0   # ctest's default
        for p in t.get("properties", []):
            if p["name"] == "TIMEOUT":
                timeout = float(p["value"])
        if t["name"] in cost:
            rows.append((cost[t["name"]] * a.factor / timeout, t["name"], cost[t["name"]],
                         timeout))
    rows.sort(reverse=True)
    for r, name, s, to in rows[:10]:
        print("%-28s %8.1f s   timeout %6.0f s   %.0fx margin" % (name, s, to, to / s))
    bad = [r for r in rows if r[0] > 1]
    for _, name, s, to in bad:
        print("under %gx: %s (%.1f s, timeout %.0f s)" % (a.factor, name, s, to))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
