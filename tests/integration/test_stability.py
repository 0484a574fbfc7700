#!/usr/bin/env python3
"""
test_stability.py: the stability job through the daemon (issue 4).

- POST a stability job with a small chart (2 gamma rows x 2 eta values: 3 tasks), poll
  until done, and check the result's fields: both equilibria with their eigenvalues,
  Lyapunov checks, Floquet multipliers and verdicts, the chart's shape, accuracy and cost;
  the unforced verdicts of MODEL.md (inverted unstable, hanging stable) and Liouville's
  identity to 1e-9 (the residual the service reports);
- the status document's spec is the canonical one, with the defaults written;
- a re-POST of the same job (spelled differently) is a cache hit: 200, cached, done,
  the same id and the same result bytes;
- a bad spec is a 422 problem with the JSON pointer of the field.

    python3 tests/integration/test_stability.py --gimbal build/it/gimbal
"""

import json
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

SPEC = {"kind": "stability", "model": {"gamma": 0.2},
        "chart": {"gamma": {"from": 0, "to": 20, "count": 2},
                  "eta": {"from": 5, "to": 10, "count": 2}}}
# The same job: key order, defaults written, integers as reals.
SAME = {"chart": {"eta": {"count": 2.0, "to": 10.0, "from": 5},
                  "gamma": {"to": 20, "count": 2, "from": 0.0}},
        "integrator": {"method": "dop853", "rtol": 1e-12},
        "model": {"gamma": 0.2, "eta": 0.12}, "kind": "stability"}


class Stability(unittest.TestCase):
    def test_job_result_and_cache(self):
        d = harness.Daemon(self, workers=2).start()
        st, hdr, doc = d.submit(SPEC, expect=(202,))
        harness.check_status_doc(self, doc, "POST stability")
        self.assertEqual(doc["kind"], "stability")
        self.assertEqual(doc["spec"]["integrator"], {"method": "dop853", "rtol": 1e-12})
        self.assertEqual(doc["spec"]["model"]["J13"], 0.13)
        job = doc["id"]
        fin = d.wait_final(job, 60)
        self.assertEqual(fin["status"], "done", fin)
        st, hdr, body = d.request("GET", "/v1/jobs/%s/result" % job)
        self.assertEqual(st, 200)
        r = json.loads(body)
        self.assertEqual(r["kind"], "stability")
        eqs = r["equilibria"]
        self.assertEqual([q["name"] for q in eqs], ["inverted", "hanging"])
        self.assertEqual(eqs[0]["state"], [0, 0, 0])
        self.assertAlmostEqual(eqs[1]["state"][1], 3.141592653589793, places=15)
        for q in eqs:
            for k in ("eigenvalues", "lyapunov_function", "floquet_multipliers",
                      "verdict", "forced_verdict"):
                self.assertIn(k, q)
            self.assertEqual(len(q["eigenvalues"]), 3)
            self.assertTrue(all(len(z) == 2 for z in q["eigenvalues"]))
            self.assertEqual(len(q["floquet_multipliers"]), 3)
            mods = [abs(complex(*z)) for z in q["floquet_multipliers"]]
            self.assertEqual(mods, sorted(mods, reverse=True), "sorted by modulus")
            lf = q["lyapunov_function"]
            for k in ("V", "positive_definite", "Vdot", "paper_Vdot_holds",
                      "negative_semidefinite", "verdict", "argument"):
                self.assertIn(k, lf)
            self.assertTrue(lf["paper_Vdot_holds"])
            self.assertLessEqual(q["floquet"]["liouville_residual"], 1e-9)
        # MODEL.md: unforced, inverted unstable and hanging stable; gamma 0.2 changes
        # neither (tests/core/test_stability.c checks this against a simulation)
        self.assertEqual([q["verdict"] for q in eqs], ["unstable", "stable"])
        self.assertEqual([q["forced_verdict"] for q in eqs], ["unstable", "stable"])
        self.assertEqual(eqs[1]["lyapunov_function"]["verdict"], "asymptotically stable")
        self.assertEqual(eqs[0]["lyapunov_function"]["verdict"], "unstable")
        chart = r["chart"]
        self.assertEqual(chart["gamma"], [0, 20])
        self.assertEqual(chart["eta"], [5, 10])
        inv = chart["verdict"]["inverted"]
        self.assertEqual(len(inv), 2)
        self.assertEqual(len(inv[0]), 2)
        self.assertEqual(inv[0], [1, 1], "no vibration: inverted unstable")
        self.assertEqual(inv[1][1], -1, "gamma 20, eta 10: inverted stabilised (Kapitza)")
        self.assertLessEqual(r["accuracy"]["error_estimate"], 1e-6)
        self.assertEqual(r["accuracy"]["tolerance"], 1e-12)
        self.assertEqual(r["cost"]["tasks"], 3)
        self.assertGreater(r["cost"]["rhs_evals"], 0)
        # the same job again, spelled differently: answered from the cache
        st, hdr, doc2 = d.submit(SAME, expect=(200,))
        self.assertTrue(doc2["cached"])
        self.assertEqual(doc2["status"], "done")
        self.assertEqual(doc2["id"], job)
        st, hdr, body2 = d.request("GET", "/v1/jobs/%s/result" % job)
        self.assertEqual(st, 200)
        self.assertEqual(body2, body)

    def test_bad_spec(self):
        d = harness.Daemon(self, workers=1).start()
        bad = {"kind": "stability", "chart": {"gamma": {"from": 0, "to": 1, "count": 2},
                                              "eta": {"from": 0, "to": 1, "count": 2}}}
        st, hdr, body = d.request("POST", "/v1/jobs", bad)
        harness.check_problem(self, st, hdr, body, 422, "/chart/eta/from", "eta from 0")
        st, hdr, body = d.request("POST", "/v1/jobs", {"kind": "stability", "initial": [0]})
        harness.check_problem(self, st, hdr, body, 422, "/initial", "unknown field")


if __name__ == "__main__":
    harness.main()
