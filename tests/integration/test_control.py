#!/usr/bin/env python3
"""
test_control.py: the control job through the daemon (issue 13), every response
validated against the served OpenAPI document by the harness.

Chaotic operating points (tests/figures/REPORT.md): gamma 3.077 from P (R+, exponent
+0.009) and gamma 2.822 from O (set O, +0.024).

- A job of every strategy with its judgement: constant torque 0.1 and periodic torque
  0.05 sin(eta tau) at 2.822, dither (the averaged reference) at 2.822, delayed feedback
  at 3.077 (K 0.05, tau_d = T: on the R+ 1T orbit, the effort falling), adaptive (the
  sampled law on gamma: mu* = 3): each judged controlled, the uncontrolled run chaotic,
  the controlled exponent negative; bang-bang at 3.069 (the core's settings): its
  switching and |e| <= delta checks passed, its exponent reported with its error.
- Delayed feedback with its target from an ihb job (from_job): the same canonical spec
  as the job with the ihb job's section point as the guess, and the orbit reached is
  the ihb job's.
- The odd-number limitation: a done result judged infeasible.
- Scan mode identical on daemons with 1 and 2 workers (less cost), and the same as
  `gimbal run --workers 2`.
- A refusal: 422 naming /strategy/delay_periods with what to change.
- A long control job cancelled by DELETE while running: `cancelled` within 1 s (the
  latency printed; the goal is 100 ms).

    python3 tests/integration/test_control.py --gimbal build/it/gimbal
"""

import json
import os
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

P = {"model": {"gamma": 3.077}, "initial": [0.085788274472, 0.295258439767, 0.221746301068]}
O = {"model": {"gamma": 2.822}, "initial": [0.12065719425, 0.371906306461, 0.284287959965]}


def spec(base, strategy, **kw):
    s = {"kind": "control", "strategy": strategy, "periods": 150, "transient_periods": 50}
    s.update(base)
    s.update(kw)
    return s


def dist(a, b):
    import math
    d = 0.0
    for k in range(3):
        e = a[k] - b[k]
        if k == 1:
            e = math.remainder(e, 2 * math.pi)
        d = max(d, abs(e))
    return d


def sans_cost(text):
    d = json.loads(text)
    d.pop("cost", None)
    return json.dumps(d, sort_keys=True)


class Control(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = harness.Daemon(None, workers=2).start()

    @classmethod
    def tearDownClass(cls):
        cls.d.stop()

    def result(self, s, timeout=120, d=None):
        d = d or self.d
        _, _, doc = d.submit(s)
        final = d.wait_final(doc["id"], timeout)
        self.assertEqual(final["status"], "done", final)
        st, _, r = d.json("GET", "/v1/jobs/%s/result" % doc["id"])
        self.assertEqual(st, 200)
        return doc["id"], r

    def controlled(self, r, what):
        j = r["judgement"]
        print("\n  %s: controlled %s: %s" % (what, j["controlled"], j["reason"][:300]))
        self.assertTrue(j["controlled"], "%s: %s" % (what, j["reason"]))
        self.assertFalse(j["infeasible"])
        self.assertEqual(r["kind"], "control")
        self.assertEqual(r["mode"], "single")
        self.assertGreater(r["uncontrolled"]["exponent"], 0)
        self.assertEqual(len(r["signal"]["u"]), len(r["controlled"]["history"]["t"]))
        per = r["effort"]["per_period"]
        self.assertEqual(len(per["rms"]), round((r["t_end"] - r["t_on"]) / r["period"]))
        self.assertEqual(len(per["max"]), len(per["rms"]))

    def test_every_strategy(self):
        jobs = [
            ("constant torque", spec(O, {"type": "constant_torque", "value": 0.1})),
            ("periodic torque", spec(O, {"type": "periodic_torque", "amplitude": 0.05})),
            ("dither (averaged)", spec(O, {"type": "dither", "amplitude": 0.5,
                                           "averaged": True})),
            ("delayed feedback", spec(P, {"type": "delayed_feedback", "gain": 0.05},
                                      periods=200, transient_periods=100)),
            ("adaptive", spec(P, {"type": "adaptive", "parameter": "gamma", "epsilon": 0.002,
                                  "x_s": 0.2557, "output": "beta_dot", "sampled": True},
                              periods=200, transient_periods=100)),
            ("bang-bang", dict(spec({"model": {"gamma": 3.069}, "initial": P["initial"]},
                                    {"type": "bang_bang", "gain": 0.01, "threshold": 0.001,
                                     "output": "alpha_dot", "channel": "alpha",
                                     "t_on_periods": 20}, periods=100, transient_periods=50))),
        ]
        ids = [(what, s, self.d.submit(s)[2]["id"]) for what, s in jobs]
        for what, s, job in ids:
            final = self.d.wait_final(job, 180)
            self.assertEqual(final["status"], "done", final)
            st, _, r = self.d.json("GET", "/v1/jobs/%s/result" % job)
            self.assertEqual(st, 200)
            self.assertEqual(r["strategy"], s["strategy"]["type"])
            if what == "bang-bang":
                # the relay's own checks; whether the motion settles is the judgement's
                j = r["judgement"]
                print("\n  %s: controlled %s: %s" % (what, j["controlled"], j["reason"][:300]))
                ck = {c["name"]: c["passed"] for c in j["checks"]}
                self.assertTrue(ck["switching"] and ck["within_threshold"], j["reason"])
                # the relay's exponent (saltation at its switches) with its error
                self.assertIsInstance(r["controlled"]["exponent"], float)
                self.assertIsInstance(r["controlled"]["exponent_error"], float)
                self.assertLessEqual(r["e_max_last"], 0.001 * (1 + 1e-5))
                continue
            self.controlled(r, what)
            c = r["controlled"]
            self.assertLess(c["exponent"] + 2 * c["exponent_error"], 0, what)
            if what == "delayed feedback":
                t = r["target"]
                self.assertTrue(t["found"])
                self.assertFalse(t["odd_number_limited"])
                self.assertLess(t["distance"], 1e-8)
                self.assertLess(r["effort"]["rms_last"], 1e-6 * r["effort"]["early_rms"])
            if what == "adaptive":
                self.assertAlmostEqual(r["parameter"]["mu_star"], 3.0, delta=1e-5)

    def test_target_from_ihb_job(self):
        ihb = {"kind": "ihb", "method": "shooting", "q": 1, "model": {"gamma": 3.077},
               "initial": P["initial"], "transient_periods": 0, "max_points": 8}
        ihb_id, ir = self.result(ihb)
        x0 = ir["section"][0]
        s = spec(P, {"type": "delayed_feedback", "gain": 0.05}, periods=200,
                 transient_periods=100, exponent=False)
        a = dict(s, target={"from_job": ihb_id})
        b = dict(s, target={"guess": x0, "q": ir["q"], "winding": ir["winding"]})
        st, _, da = self.d.json("POST", "/v1/jobs", a)
        self.assertIn(st, (200, 202), da)
        st, _, db = self.d.json("POST", "/v1/jobs", b)
        self.assertIn(st, (200, 202), db)
        self.assertEqual(da["id"], db["id"], "from_job is the ihb job's numbers")
        self.assertEqual(da["spec"]["target"]["guess"], x0)
        final = self.d.wait_final(da["id"], 120)
        self.assertEqual(final["status"], "done", final)
        _, _, r = self.d.json("GET", "/v1/jobs/%s/result" % da["id"])
        self.assertTrue(r["judgement"]["controlled"], r["judgement"]["reason"])
        self.assertLess(dist(r["controlled"]["section"]["x"][-1], x0), 1e-8)
        st, hdr, body = self.d.request("POST", "/v1/jobs", dict(
            s, target={"from_job": "0" * 64}))
        harness.check_problem(self, st, hdr, body, 422, pointer="/target/from_job",
                              what="an unknown ihb job")

    def test_odd_number(self):
        s = spec(O, {"type": "delayed_feedback", "gain": 0.05}, periods=20,
                 transient_periods=10, exponent=False,
                 target={"guess": [0, 3.141592653589793, 0]})
        _, r = self.result(s)
        self.assertTrue(r["target"]["odd_number_limited"])
        self.assertTrue(r["judgement"]["infeasible"])
        self.assertFalse(r["judgement"]["controlled"])
        self.assertIn("odd-number", r["judgement"]["reason"])

    def test_scan_workers(self):
        s = spec(O, {"type": "constant_torque", "t_on_periods": 50}, periods=100,
                 transient_periods=40,
                 scan={"parameter": "value", "from": 0, "to": 0.2, "count": 5})
        texts = []
        for w in (1, 2):
            d = harness.Daemon(self, workers=w).start()
            job, _ = self.result(s, d=d)
            st, _, body = d.request("GET", "/v1/jobs/%s/result" % job)
            self.assertEqual(st, 200)
            texts.append(body.decode())
            d.stop()
        self.assertEqual(sans_cost(texts[0]), sans_cost(texts[1]))
        p = harness.run_cli(["run", "-", "--no-cache", "--workers", "2"],
                            input=json.dumps(s).encode(), timeout=120)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(sans_cost(p.stdout.decode()), sans_cost(texts[0]))
        r = json.loads(texts[0])
        self.assertEqual(r["mode"], "scan")
        self.assertEqual(r["cost"]["tasks"], 2)   # the uncontrolled run, 5 rows batched
        self.assertIn("batched tangent", r["accuracy"]["batched"])
        self.assertGreater(r["scan"]["exponent"][0], 0)
        self.assertTrue(all(e < 0 for e in r["scan"]["exponent"][1:]))

    def test_refusal(self):
        s = spec(P, {"type": "delayed_feedback", "delay_periods": 400})
        st, hdr, body = self.d.request("POST", "/v1/jobs", s)
        harness.check_problem(self, st, hdr, body, 422, pointer="/strategy/delay_periods",
                              what="a delay longer than the run")
        self.assertIn(b"give periods >= 400", body)

    def test_cancel(self):
        s = spec(P, {"type": "delayed_feedback", "gain": 0.05}, periods=100000,
                 transient_periods=100)
        _, _, doc = self.d.submit(s)
        job = doc["id"]
        self.d.wait_until(job, lambda x: x["status"] == "running" and x["progress"] > 0,
                          30, "running with progress")
        t0 = time.monotonic()
        st, _, body = self.d.request("DELETE", "/v1/jobs/" + job)
        self.assertIn(st, (200, 202, 204), body)
        final = self.d.wait_final(job, timeout=5)
        latency = time.monotonic() - t0
        print("\n  control 1e5 periods: cancelled %.1f ms after the DELETE" % (1e3 * latency))
        self.assertEqual(final["status"], "cancelled", final)
        self.assertLess(latency, 1.0)


if __name__ == "__main__":
    harness.main()
