#!/usr/bin/env python3
"""Check that REPORT.md is what the current build computes.

    python3 tests/figures/check_report.py --gimbal build/release/gimbal

Reads the table between <!-- checks:begin --> and <!-- checks:end --> of REPORT.md (spec,
field, value, tolerance; written by make_report.py), re-runs those specs from
tests/figures/specs/ (--no-cache, two processes) and compares each field: numbers within
the tolerance, strings exactly. Also checks that every spec the report names exists.
Exit status 0 when all agree. Standard library only; no timing assertions.
"""
import argparse
import os
import re
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gimbaljobs as gj  # noqa: E402


def parse_checks(text):
    m = re.search(r"<!-- checks:begin -->\n(.*?)<!-- checks:end -->", text, re.S)
    if not m:
        raise SystemExit("REPORT.md has no checks table")
    rows = []
    for line in m.group(1).splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 4 or cells[0] in ("spec", "---"):
            continue
        rows.append(tuple(cells))
    return rows


def parse_value(s):
    try:
        return float(s)
    except ValueError:
        return s


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--gimbal", required=True)
    ap.add_argument("--report", default=os.path.join(gj.HERE, "REPORT.md"))
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    with open(args.report) as f:
        text = f.read()
    failures = []
    named = sorted(set(re.findall(r"`specs/([A-Za-z0-9_.+-]+)\.json`", text)))
    for n in named:
        if not os.path.exists(os.path.join(gj.SPEC_DIR, n + ".json")):
            failures.append("the report names specs/%s.json, which does not exist" % n)
    rows = parse_checks(text)
    if not rows:
        failures.append("the checks table is empty")
    specs = sorted(set(r[0] for r in rows))
    paths = {os.path.join(gj.SPEC_DIR, s + ".json"): s for s in specs}
    runner = gj.Runner(args.gimbal, jobs=args.jobs)
    res = {paths[p]: r for p, r in runner.run_files(sorted(paths)).items()}
    for spec, field, want, tol in rows:
        r = res[spec]
        if r.get("_failed"):
            failures.append("%s: the job failed: %s" % (spec, r.get("problem")))
            continue
        try:
            got = gj.get_path(r, field)
        except (KeyError, IndexError, TypeError, ValueError):
            failures.append("%s: no field %s in the result" % (spec, field))
            continue
        w = parse_value(want)
        if isinstance(w, float) and isinstance(got, (int, float)) and not isinstance(got, bool):
            ok = abs(got - w) <= float(tol) + 1e-12
        else:
            ok = str(got) == want
        status = "ok  " if ok else "FAIL"
        print("%s %-24s %-32s report %-10s now %-22s tol %s" % (status, spec, field, want,
                                                                got, tol))
        if not ok:
            failures.append("%s %s: the report says %s, the build computes %s (tolerance %s)"
                            % (spec, field, want, got, tol))
    print("%d checks on %d specs, %d spec names verified" % (len(rows), len(specs), len(named)))
    if failures:
        print("\nREPORT.md is stale or wrong; regenerate it with tests/figures/make_report.py:")
        for f in failures:
            print("  " + f)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
