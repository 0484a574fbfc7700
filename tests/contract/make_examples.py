#!/usr/bin/env python3
"""
make_examples.py: the examples of the served OpenAPI document, taken from real runs.

For each job kind, a small spec that shows what the kind is for is run with
`gimbal run --no-cache` and its result, exactly as printed, is written with the spec to
server/openapi_examples.json ({"<kind>": {"summary", "spec", "result"}}, kinds in the
order of api/kinds.c, indent 2). api/openapi.c places them as the POST /v1/jobs request
examples, the result response's examples and the `example` of the <Kind>Spec and
<Kind>Result schemas. Each result is kept under about 15 KB (few output points, few
harmonics), so that the document stays readable.

    python3 tests/contract/make_examples.py [--gimbal build/release/gimbal]
    python3 tests/contract/make_examples.py --check     # the ctest test examples_check

--check writes nothing: it re-runs every stored example spec and compares the new result
with the stored one (reals to a relative REL_TOL, below), ignoring only the wall-clock fields (VARYING below: the only fields
that differed between two runs of each example), and exits 1 on any other difference, on
a stored spec that is not the one this script would write (regenerate), or on a kind
without an example.

Standard library only.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXAMPLES_JSON = os.path.join(ROOT, "server", "openapi_examples.json")
T = 2 * math.pi / 0.12  # the forcing period at the paper's eta

# Wall-clock fields, by kind (paths of keys from the result's root). Found by running
# every example twice: nothing else differs (the computations are deterministic and the
# result bytes do not depend on --workers).
VARYING = {
    "simulate": [("cost", "wall_s")],
    "bifurcation": [("cost", "wall_s")],
    "lyapunov": [("cost", "wall_s")],
    "stability": [("cost", "wall_s")],
    "ihb": [("cost", "wall_s"), ("cost", "solve_s"), ("cost", "hill_s")],
    "basin": [("cost", "wall_s"), ("cost", "cells_per_second"), ("cost", "wall_image_s"),
              ("cost", "wall_map_s"), ("cost", "wall_settle_s"), ("cost", "wall_check_s"),
              ("cost", "wall_fractal_s")],
    "control": [("cost", "wall_s")],
}

# (kind, summary, spec), in the order of gb_job_kinds (api/kinds.c).
EXAMPLES = [
    ("simulate",
     "Four forcing periods of the 2T attractor at gamma 2.7 after a 20 T transient, "
     "8 samples and the Poincare points, error-targeted (1e-8)",
     {"kind": "simulate", "model": {"gamma": 2.7}, "initial": [1, 3, 0],
      "transient": 20 * T, "t_end": 24 * T, "integrator": {"error": 1e-8},
      "output": {"max_points": 8}}),
    ("bifurcation",
     "One attractor's branch followed over gamma 2.7, 2.8, 2.9 from (1, 3, 0): period 2, "
     "chaos (period 0, positive largest exponent), a rotating period 1",
     {"kind": "bifurcation", "parameter": "gamma", "values": [2.7, 2.8, 2.9],
      "mode": "follow", "initial": [1, 3, 0], "transient_periods": 100,
      "sample_periods": 16, "lyapunov": True}),
    ("lyapunov",
     "The Lyapunov spectrum at gamma 2.6 (chaotic: the largest exponent is positive) "
     "over 200 forcing periods, with standard errors and the sum rule",
     {"kind": "lyapunov", "model": {"gamma": 2.6}, "periods": 200}),
    ("stability",
     "The two equilibria at gamma 2.7: eigenvalues, the paper's Lyapunov functions "
     "checked, Floquet multipliers, and a 3 x 2 chart of the forced verdict",
     {"kind": "stability", "model": {"gamma": 2.7},
      "chart": {"gamma": {"from": 0, "to": 3, "count": 3},
                "eta": {"from": 0.12, "to": 0.24, "count": 2}}}),
    ("ihb",
     "The rotating 1T orbit at gamma 2.9 by incremental harmonic balance from the "
     "trajectory guess, with few harmonics (N = 96: truncation error about 0.07) to keep "
     "the example short; its Floquet multipliers and Hill's",
     {"kind": "ihb", "model": {"gamma": 2.9}, "q": 1, "harmonics": 96,
      "initial": [1, 3, 0], "max_points": 8, "hill_harmonics": 64}),
    ("basin",
     "The basins of the rotating pair R+ and R- (winding +1 and -1) at gamma 2.9 on the "
     "section scene x1 = 0, beta over 2 pi, beta_dot in [-3, 3], 21 x 21 cells (lazy "
     "MICM, the scene's default), every cell's label checked by true integration",
     {"kind": "basin", "model": {"gamma": 2.9},
      "grid": {"x1": 0, "beta": {"from": -math.pi, "to": math.pi, "count": 21},
               "beta_dot": {"from": -3, "to": 3, "count": 21}},
      "check_cells": 441}),
    ("control",
     "Delayed feedback (Pyragas, K 0.05, tau_d = T on beta_dot, as a torque on beta) at "
     "the chaotic gamma 3.077 (R+): the target, the R+ 1T orbit left by a period "
     "doubling, found by shooting; the controlled run reaches it with the effort falling "
     "towards zero and a negative exponent of the delay system (short runs and few "
     "samples, to keep the example small)",
     {"kind": "control", "model": {"gamma": 3.077},
      "initial": [0.085788274472, 0.295258439767, 0.221746301068],
      "strategy": {"type": "delayed_feedback", "gain": 0.05, "t_on_periods": 20},
      "periods": 120, "transient_periods": 60,
      "output": {"max_points": 6, "section_points": 3}}),
]


def run(gimbal, spec, tmp):
    """The result of spec by `gimbal run --no-cache` (parsed, key order kept) and its
    size in bytes."""
    path = os.path.join(tmp, "spec.json")
    with open(path, "w") as f:
        json.dump(spec, f)
    proc = subprocess.run([gimbal, "run", path, "--no-cache", "--db",
                           os.path.join(tmp, "unused.db"), "--workers", "2"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=300)
    if proc.returncode != 0:
        sys.exit("gimbal run failed (%d) on %s:\n%s" % (
            proc.returncode, json.dumps(spec), proc.stderr.decode(errors="replace")))
    return json.loads(proc.stdout), len(proc.stdout)


def drop(doc, paths):
    """A copy of doc without the fields at paths."""
    doc = json.loads(json.dumps(doc))
    for keys in paths:
        at = doc
        for k in keys[:-1]:
            at = at.get(k) if isinstance(at, dict) else None
        if isinstance(at, dict):
            at.pop(keys[-1], None)
    return doc


# Reals are compared to this relative tolerance, everything else exactly. The
# integrations are bitwise reproducible, but the values that pass through LAPACK on
# OpenBLAS (ihb's multipliers, the stability chart's eigenvalues) move in the last digits
# with the memory alignment of their arrays (measured: the asan build's allocator gives
# relative differences up to 2e-13 in hill_error and multiplier_error, 1e-15 in a chart
# modulus); 1e-9 leaves four orders of margin and still catches any change of method.
REL_TOL = 1e-9


def same_number(a, b):
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, int) and isinstance(b, int):
        return a == b
    return abs(a - b) <= REL_TOL * max(abs(a), abs(b))


def differences(a, b, where=""):
    """Pointers (and values) at which a and b differ: types, keys, order of keys, values
    (integers and strings exactly, reals to REL_TOL)."""
    out = []
    if isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b) and set(a) == set(b):
            out.append("%s: keys in another order" % (where or "/"))
        for k in a:
            if k not in b:
                out.append("%s/%s: missing in the new result" % (where, k))
            else:
                out += differences(a[k], b[k], "%s/%s" % (where, k))
        out += ["%s/%s: new in the new result" % (where, k) for k in b if k not in a]
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append("%s: %d items stored, %d now" % (where, len(a), len(b)))
        for i, (x, y) in enumerate(zip(a, b)):
            out += differences(x, y, "%s/%d" % (where, i))
    elif (isinstance(a, (int, float)) and isinstance(b, (int, float)) and
          not isinstance(a, bool) and not isinstance(b, bool)):
        if not same_number(a, b):
            out.append("%s: stored %s, now %s" % (where or "/", json.dumps(a), json.dumps(b)))
    elif type(a) is not type(b) or a != b:
        out.append("%s: stored %s, now %s" % (where or "/", json.dumps(a), json.dumps(b)))
    return out


def generate(gimbal, path):
    doc = {}
    with tempfile.TemporaryDirectory(prefix="gimbal-examples-") as tmp:
        for kind, summary, spec in EXAMPLES:
            result, size = run(gimbal, spec, tmp)
            if result.get("kind") != kind:
                sys.exit("%s: the result is of kind %r" % (kind, result.get("kind")))
            doc[kind] = {"summary": summary, "spec": spec, "result": result}
            print("%-12s %6d bytes of result" % (kind, size))
    with open(path, "w") as f:
        json.dump(doc, f, indent=2)
        f.write("\n")
    print("wrote %s (%d bytes)" % (os.path.relpath(path), os.path.getsize(path)))


def check(gimbal, path):
    with open(path) as f:
        stored = json.load(f)
    failures = []
    with tempfile.TemporaryDirectory(prefix="gimbal-examples-") as tmp:
        for kind, summary, spec in EXAMPLES:
            ex = stored.get(kind)
            if not isinstance(ex, dict) or "spec" not in ex or "result" not in ex:
                failures.append("%s: no example in %s" % (kind, path))
                continue
            if ex["spec"] != spec or ex.get("summary") != summary:
                failures.append("%s: the stored spec or summary is not this script's: "
                                "regenerate (make_examples.py without --check)" % kind)
            result, size = run(gimbal, ex["spec"], tmp)
            diff = differences(drop(ex["result"], VARYING[kind]),
                               drop(result, VARYING[kind]))
            print("%-12s %6d bytes: %s" % (kind, size,
                                           "same" if not diff else "%d differences" % len(diff)))
            failures += ["%s: %s" % (kind, d) for d in diff[:20]]
            if len(diff) > 20:
                failures.append("%s: ... and %d more" % (kind, len(diff) - 20))
    extra = [k for k in stored if k not in VARYING]
    failures += ["%s: an example of an unknown kind" % k for k in extra]
    for line in failures:
        print("FAIL " + line)
    return 1 if failures else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[1])
    ap.add_argument("--gimbal", default=os.path.join(ROOT, "build", "release", "gimbal"),
                    help="the gimbal program (default: build/release/gimbal)")
    ap.add_argument("--examples", default=EXAMPLES_JSON,
                    help="the examples file (default: server/openapi_examples.json)")
    ap.add_argument("--check", action="store_true",
                    help="re-run the stored specs and compare; write nothing")
    args = ap.parse_args()
    if not os.access(args.gimbal, os.X_OK):
        sys.exit("no gimbal program at %s (build it, or give --gimbal)" % args.gimbal)
    if args.check:
        sys.exit(check(args.gimbal, args.examples))
    generate(args.gimbal, args.examples)


if __name__ == "__main__":
    main()
