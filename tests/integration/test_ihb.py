#!/usr/bin/env python3
"""
test_ihb.py: the ihb job through the daemon (issue 5, must-show 1 and 2).

- A rotating 1T solution (gamma 2.9 from (1, 3, 0), winding -1, automatic N with
  truncation_tol 1e-6): converged (residual <= tol), its fields, and its section point
  equals the simulate job's last Poincare point from the same state after 300 periods
  (beta modulo 2 pi) within its own truncation_error plus 1e-8 (the attractor's
  multiplier 0.38 leaves nothing of the transient; simulate's rtol 1e-10 error is far
  below); Hill's stability equals the monodromy's.
- An oscillating 2T solution (gamma 2.7, q 2, from (1, 3, 0), N = 384 given): both section
  points against simulate's last two, within its truncation_error plus 1e-8.
- An unstable solution: gamma 2.7, q 1, guess "shooting" from the 2T attractor lands on
  the unstable 1T orbit (a multiplier beyond -1: numerical integration cannot reach
  it); ihb reports stable false, and its largest multiplier agrees with the shooting
  method's job to 1e-3 relative (the monodromy from the IHB state, whose error is its
  truncation estimate, amplified by |mu| ~ 63).
- A continuation job (R+ from (-2, -3, -3) at gamma 2.95 over [2.86, 3.08], up to 4T):
  a branch with a fold (|mu - 1| <= 1e-6) and a period doubling (|mu + 1| <= 1e-6, its
  gamma within 1.5e-3 of the scan's 3.054, tests/figures/REPORT.md); the 2T branch
  beyond it (q 2, starting at it) with its own period doubling near 3.064; and the
  bifurcation job on either side of the first doubling (fixed mode, gamma -/+ 2e-3, from
  the doubling's section state, 400 periods) finds period 1 below and 2 above.

    python3 tests/integration/test_ihb.py --gimbal build/it/gimbal
"""

import json
import math
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

T = 2 * math.pi / 0.12


def dist(a, b):
    """Max-norm distance of two states, beta modulo 2 pi."""
    d = 0.0
    for i in range(3):
        e = a[i] - b[i]
        if i == 1:
            e = math.remainder(e, 2 * math.pi)
        d = max(d, abs(e))
    return d


class Ihb(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = harness.Daemon(None, workers=2).start()

    @classmethod
    def tearDownClass(cls):
        cls.d.stop()

    def submit(self, spec):
        st, _, doc = self.d.submit(spec, expect=(200, 202))
        return doc["id"]

    def result(self, job, timeout=60):
        fin = self.d.wait_final(job, timeout)
        self.assertEqual(fin["status"], "done", fin)
        st, _, body = self.d.request("GET", "/v1/jobs/%s/result" % job)
        self.assertEqual(st, 200)
        return json.loads(body)

    def simulate_section(self, gamma, x0, periods):
        return {"kind": "simulate", "model": {"gamma": gamma}, "initial": x0,
                "t_end": T * periods, "integrator": {"method": "dop853", "rtol": 1e-10},
                "output": {"max_points": 2}}

    def check_solution(self, r, q):
        for k in ("coefficients", "residual", "iterations", "orbit", "section",
                  "truncation_error", "floquet_multipliers", "hill", "stable",
                  "hill_stable", "accuracy", "cost"):
            self.assertIn(k, r)
        self.assertEqual(r["q"], q)
        self.assertEqual(len(r["section"]), q)
        self.assertLessEqual(r["residual"], r["accuracy"]["tol"])
        self.assertEqual(len(r["floquet_multipliers"]), 3)
        n = 2 * r["accuracy"]["harmonics"] + 1
        for c in ("x1", "x2", "x3"):
            self.assertEqual(len(r["coefficients"][c]), n)
        for s in r["section"]:
            self.assertLessEqual(abs(s[1]), math.pi)

    def test_from_job(self):
        # a solution at gamma 2.9, then the same orbit from its coefficients at 2.91
        first = self.submit({"kind": "ihb", "model": {"gamma": 2.9}, "q": 1,
                             "harmonics": 128, "initial": [1, 3, 0], "max_points": 8,
                             "hill_harmonics": 16})
        a = self.result(first)
        st, _, doc = self.d.submit({"kind": "ihb", "model": {"gamma": 2.91},
                                    "harmonics": 128, "from_job": first, "max_points": 8,
                                    "hill_harmonics": 16}, expect=(202,))
        self.assertIn("coefficients", doc["spec"])
        self.assertNotIn("from_job", doc["spec"])
        self.assertEqual(doc["spec"]["winding"], a["winding"])
        b = self.result(doc["id"])
        self.assertEqual(b["winding"], a["winding"])
        # a nearby orbit: the section moves a little, not onto another solution
        self.assertLess(max(abs(x - y) for x, y in zip(a["section"][0], b["section"][0])), 0.05)
        st, _, prob = self.d.json("POST", "/v1/jobs", {"kind": "ihb", "from_job": "0" * 64})
        self.assertEqual(st, 422)
        self.assertEqual(prob["pointer"], "/from_job")

    def test_issue10(self):
        # The 2T at gamma 2.7 from (1, 3, 0) to 1e-6 (before: no convergence at N = 96)
        # against the shooting job; the 4T at 3.0648 with the shooting guess (before: no
        # convergence at N = 64): 1e-6 is out of reach at N <= 1024, a 422 refusal naming
        # truncation_tol (a failed job whose problem the contract validates).
        two = self.submit({"kind": "ihb", "model": {"gamma": 2.7}, "q": 2,
                           "initial": [1, 3, 0], "truncation_tol": 1e-6, "max_points": 4})
        two_sh = self.submit({"kind": "ihb", "method": "shooting", "model": {"gamma": 2.7},
                              "q": 2, "initial": [1, 3, 0], "max_points": 4})
        four = self.submit({"kind": "ihb", "model": {"gamma": 3.0648}, "q": 4,
                            "initial": [0, 0, 0.6], "guess": "shooting", "max_points": 4})
        r = self.result(two, 120)
        s = self.result(two_sh)
        d = max(dist(a, b) for a, b in zip(r["section"], s["section"]))
        print("\n  2T gamma 2.7 to 1e-6: N = %d, |ihb - shooting| %.2e, truncation error "
              "%.2e" % (r["accuracy"]["harmonics"], d, r["truncation_error"]))
        self.assertLessEqual(r["truncation_error"], 1e-6)
        self.assertLessEqual(d, r["truncation_error"] + 1e-8)
        self.assertGreater(dist(r["section"][0], r["section"][1]), 1e-3)
        fin = self.d.wait_final(four, 120)
        print("  4T gamma 3.0648, shooting guess, 1e-6: %s %s" % (
            fin["status"], fin.get("error", fin.get("problem"))))
        self.assertEqual(fin["status"], "failed", fin)
        prob = fin.get("error") or fin.get("problem") or {}
        self.assertEqual(prob.get("status"), 422, fin)
        self.assertEqual(prob.get("pointer"), "/truncation_tol", fin)

    def test_solutions_and_continuation(self):
        # All jobs at once: the two workers share them.
        rot = self.submit({"kind": "ihb", "model": {"gamma": 2.9}, "q": 1,
                           "truncation_tol": 1e-6, "initial": [1, 3, 0],
                           "max_points": 8, "hill_harmonics": 64})
        rot_sim = self.submit(self.simulate_section(2.9, [1, 3, 0], 300))
        osc = self.submit({"kind": "ihb", "model": {"gamma": 2.7}, "q": 2, "harmonics": 384,
                           "initial": [1, 3, 0], "max_points": 8, "hill_harmonics": 32})
        osc_sim = self.submit(self.simulate_section(2.7, [1, 3, 0], 300))
        uns = self.submit({"kind": "ihb", "model": {"gamma": 2.7}, "q": 1, "harmonics": 256,
                           "guess": "shooting", "initial": [1, 3, 0], "max_points": 8,
                           "hill_harmonics": 32})
        uns_sh = self.submit({"kind": "ihb", "method": "shooting", "model": {"gamma": 2.7},
                              "q": 1, "initial": [1, 3, 0], "max_points": 8})
        cont = self.submit({"kind": "ihb", "method": "shooting", "model": {"gamma": 2.95},
                            "initial": [-2, -3, -3], "max_points": 4,
                            "continuation": {"parameter": "gamma", "from": 2.86, "to": 3.08,
                                             "max_points": 200, "max_period": 4}})

        # Rotating 1T against simulate.
        r = self.result(rot)
        self.check_solution(r, 1)
        self.assertEqual(r["winding"], -1)
        self.assertTrue(r["stable"])
        self.assertTrue(r["accuracy"]["hill_resolved"])
        self.assertEqual(r["stable"], r["hill_stable"])
        self.assertLessEqual(r["truncation_error"], 1e-6)
        s = self.result(rot_sim)
        d = dist(r["section"][0], s["poincare"][-1])
        print("\n  rotating 1T: N = %d, |ihb - simulate| on the section %.2e, truncation "
              "error %.2e" % (r["accuracy"]["harmonics"], d, r["truncation_error"]))
        self.assertLessEqual(d, r["truncation_error"] + 1e-8)

        # Oscillating 2T against simulate: the pair of section points in either order.
        r = self.result(osc)
        self.check_solution(r, 2)
        self.assertEqual(r["winding"], 0)
        self.assertTrue(r["stable"])
        # its Hill matrix at 32 harmonics is under-resolved: said so, no numbers
        self.assertFalse(r["accuracy"]["hill_resolved"])
        self.assertIsNone(r["hill"])
        self.assertEqual(r["accuracy"]["multipliers_trusted"], "floquet_multipliers")
        s = self.result(osc_sim)
        p = s["poincare"]
        d = min(max(dist(r["section"][0], p[-2]), dist(r["section"][1], p[-1])),
                max(dist(r["section"][0], p[-1]), dist(r["section"][1], p[-2])))
        print("  oscillating 2T: N = 384, |ihb - simulate| %.2e, truncation error %.2e" % (
            d, r["truncation_error"]))
        self.assertLessEqual(d, r["truncation_error"] + 1e-8)

        # Unstable 1T via the shooting guess.
        r = self.result(uns)
        self.check_solution(r, 1)
        self.assertFalse(r["stable"])
        sh = self.result(uns_sh)
        self.assertFalse(sh["stable"])
        m, ms = r["floquet_multipliers"][0], sh["floquet_multipliers"][0]
        print("  unstable 1T: mu1 ihb %.6f, shooting %.6f" % (m[0], ms[0]))
        self.assertLess(ms[0], -1)
        self.assertLessEqual(abs(m[0] - ms[0]), 1e-3 * abs(ms[0]))
        self.assertLessEqual(dist(r["section"][0], sh["section"][0]),
                             r["truncation_error"] + 1e-8)

        # Continuation: the branch, its doublings, the 2T branch beyond the first.
        r = self.result(cont)
        br, bifs, brs = r["branch"], r["bifurcations"], r["branches"]
        n = len(br["parameter"])
        self.assertGreater(n, 10)
        for k in ("section", "stable", "multipliers", "max_multiplier", "arclength"):
            self.assertEqual(len(br[k]), n, k)
        self.assertEqual(br["winding"], 1)
        self.assertEqual(br["ends"], ["bound", "bound"])
        self.assertTrue(any(br["stable"]) and not all(br["stable"]))
        folds = [f for f in bifs if f["type"] == "fold" and f["branch"] == 0]
        pds = [f for f in bifs if f["type"] == "period_doubling" and f["branch"] == 0]
        self.assertEqual(len(folds), 1)
        self.assertLessEqual(abs(folds[0]["multiplier"][0] - 1), 1e-6)
        self.assertEqual(len(pds), 1)
        pd = pds[0]
        self.assertLessEqual(abs(pd["multiplier"][0] + 1), 1e-6)
        self.assertTrue(all(f["located"] for f in bifs))
        self.assertLessEqual(abs(pd["parameter"] - 3.054), 1.5e-3)
        self.assertEqual(pd["switched_to"], 1)
        two = brs[0]
        self.assertEqual(two["q"], 2)
        self.assertEqual(two["from_bifurcation"], bifs.index(pd))
        self.assertEqual(two["parameter"][0], pd["parameter"])
        self.assertGreater(max(two["parameter"]), pd["parameter"])
        self.assertEqual(len(two["section"][1]), 2)
        pd2 = [f for f in bifs if f["type"] == "period_doubling" and f["branch"] == 1]
        self.assertEqual(len(pd2), 1)
        self.assertLessEqual(abs(pd2[0]["parameter"] - 3.064), 1.5e-3)
        print("  continuation: fold %.6f, period doublings %s, %d branches, %.2f s" % (
            folds[0]["parameter"],
            ["%.6f (%dT)" % (f["parameter"], f["q"]) for f in bifs
             if f["type"] == "period_doubling"], 1 + len(brs), r["cost"]["continuation_s"]))

        # The bifurcation job on either side of the first doubling.
        g = pd["parameter"]
        b = self.result(self.submit({
            "kind": "bifurcation", "mode": "fixed", "values": [g - 2e-3, g + 2e-3],
            "initial": pd["section"][0], "transient_periods": 400, "sample_periods": 16}))
        print("  bifurcation job at %.4f / %.4f: period %s" % (g - 2e-3, g + 2e-3,
                                                             b["period"]))
        self.assertEqual(b["period"], [1, 2])


if __name__ == "__main__":
    harness.main()
