#!/usr/bin/env python3
"""
test_accuracy.py: the service's stroboscopic section against an independent integration.

The reference is written here, in pure Python, from the equations of MODEL.md (not from
the C code): a Gragg-Bulirsch-Stoer extrapolation method (modified midpoint rule with
Aitken-Neville polynomial extrapolation in h^2, step-number sequence 2, 4, ..., 16: order
16) on a fixed macro step H = T / N, so that every macro step boundary set contains the
section times n T. Roundoff is kept down by carrying increments relative to the step's
start and adding them with Kahan compensated summation.

The reference checks itself first: two macro steps (T/300 and T/400) must agree to 1e-9 on
every component of every section point. Then the service's section points for the spec of
the task (gamma 2.7, initial (1, 3, 0), t_end 20 T, dopri5 rtol 1e-10 atol 1e-12) must agree
with the reference to 1e-7 (absolute, per component).

Honesty (issue 10): the saturated fig8-chaos run is flagged beyond a measured horizon,
and the Lyapunov exponents of the periodic gamma 2.9 orbit match its shooting multipliers
with an error free of the QR start-up (which, unaligned, is the reported bias).

    python3 tests/integration/test_accuracy.py --gimbal build/it/gimbal
"""

import math
import os
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

SELF_TOL = 1e-9
SERVICE_TOL = 1e-7


def make_rhs(p):
    """The right-hand side of MODEL.md, with m = 0."""
    J11, J12, J13 = p["J11"], p["J12"], p["J13"]
    J22, J23, J33 = p["J22"], p["J23"], p["J33"]
    k1, k2, gamma, eta = p["k1"], p["k2"], p["gamma"], p["eta"]
    sin, cos = math.sin, math.cos

    def f(tau, x1, x2, x3):
        s, c = sin(x2), cos(x2)
        s2, c2 = sin(2 * x2), cos(2 * x2)
        K = J22 * s * s + J33 * c * c - J23 * s2
        B = J12 * s + J13 * c
        Z = (J22 - J33) * s2 - 2 * J23 * c2
        Jb = J12 * c - J13 * s
        A = J11 * K - B * B
        u = -Z * x1 * x3 + Jb * x3 * x3 - k1 * x1
        v = 0.5 * Z * x1 * x1 + J11 * (1 + gamma * sin(eta * tau)) * s - k2 * x3
        return (J11 * u + B * v) / A, x3, (K * v + B * u) / A

    return f


SEQ = (2, 4, 6, 8, 10, 12, 14, 16)
# Aitken-Neville factors 1 / ((n_j / n_{j-k})^2 - 1)
COEF = [[0.0] + [1.0 / ((SEQ[j] / SEQ[j - k]) ** 2 - 1) for k in range(1, j + 1)]
        for j in range(len(SEQ))]


def gbs_increment(f, t, y, H):
    """The increment y(t + H) - y(t) of one Gragg-Bulirsch-Stoer macro step."""
    y1, y2, y3 = y
    f0 = f(t, y1, y2, y3)
    prev_row = None
    for j, n in enumerate(SEQ):
        h = H / n
        h2 = 2 * h
        a1, a2, a3 = 0.0, 0.0, 0.0                      # z_{m-1} - y
        b1, b2, b3 = h * f0[0], h * f0[1], h * f0[2]    # z_m - y
        for m in range(1, n):
            g1, g2, g3 = f(t + m * h, y1 + b1, y2 + b2, y3 + b3)
            a1, a2, a3, b1, b2, b3 = b1, b2, b3, a1 + h2 * g1, a2 + h2 * g2, a3 + h2 * g3
        row = [(b1, b2, b3)]
        for k in range(1, j + 1):
            cur, old, c = row[k - 1], prev_row[k - 1], COEF[j][k]
            row.append((cur[0] + (cur[0] - old[0]) * c, cur[1] + (cur[1] - old[1]) * c,
                        cur[2] + (cur[2] - old[2]) * c))
        prev_row = row
    return prev_row[-1]


def reference_section(params, x0, n_periods, steps_per_period):
    """States at tau = n T, n = 0 .. n_periods."""
    f = make_rhs(params)
    T = 2 * math.pi / params["eta"]
    H = T / steps_per_period
    y = list(x0)
    comp = [0.0, 0.0, 0.0]
    out = [tuple(y)]
    for n in range(n_periods):
        for i in range(steps_per_period):
            d = gbs_increment(f, n * T + i * H, y, H)
            for k in range(3):                            # Kahan summation
                dk = d[k] - comp[k]
                s = y[k] + dk
                comp[k] = (s - y[k]) - dk
                y[k] = s
        out.append(tuple(y))
    return out


def max_dev(a, b):
    return max(abs(p - q) for u, v in zip(a, b) for p, q in zip(u, v))


class Accuracy(unittest.TestCase):
    def test_section_against_independent_reference(self):
        spec = harness.SPEC
        # Start the service's job first; it computes while the reference runs.
        d = harness.Daemon(self, workers=2).start()
        _, _, doc = d.submit(spec)

        params = dict(harness.PAPER_MODEL)
        params.update(spec["model"])
        T = 2 * math.pi / params["eta"]
        self.assertAlmostEqual(T, harness.T_PERIOD, delta=1e-12)
        n_periods = round(spec["t_end"] / T)
        self.assertEqual(n_periods, 20)
        t0 = time.monotonic()
        ref_a = reference_section(params, spec["initial"], n_periods, 300)
        ref_b = reference_section(params, spec["initial"], n_periods, 400)
        t_ref = time.monotonic() - t0
        self_dev = max_dev(ref_a, ref_b)
        print("\n  reference (GBS order 16, H = T/300 and T/400): %.1f s, self-convergence %.2e"
              % (t_ref, self_dev))
        self.assertLess(self_dev, SELF_TOL, "the reference did not converge")
        ref = ref_b

        final = d.wait_final(doc["id"], 60)
        self.assertEqual(final["status"], "done", final)
        st, _, r = d.json("GET", "/v1/jobs/%s/result" % doc["id"])
        self.assertEqual(st, 200)
        pt, px = r["poincare_t"], r["poincare"]
        self.assertEqual(len(pt), n_periods + 1, "section points n = 0..20")
        worst, where = 0.0, None
        for tt, row in zip(pt, px):
            n = round(tt / T)
            self.assertLess(abs(tt - n * T), 1e-9)
            self.assertTrue(0 <= n <= n_periods)
            for k in range(3):
                dev = abs(row[k] - ref[n][k])
                if dev > worst:
                    worst, where = dev, (n, k)
        print("  service vs reference: max deviation %.3e (at n = %s, component x%d) over "
              "%d section points; service: %s steps, %s RHS evaluations, error_estimate %s"
              % (worst, where and where[0], where and where[1] + 1, len(pt),
                 r["cost"]["steps"], r["cost"]["rhs_evals"], r["accuracy"]["error_estimate"]))
        self.assertLess(worst, SERVICE_TOL,
                        "section point n = %d, x%d deviates by %.3e" % (where[0], where[1] + 1, worst))
        Accuracy.reference = ref
        # the reported error estimate is not overconfident
        print("  error_estimate / deviation = %.1f" % (r["accuracy"]["error_estimate"] / worst))
        self.assertGreaterEqual(r["accuracy"]["error_estimate"], worst)
        # the attractor reached is the period-2 orbit: a sanity check on the reference too
        self.assertLess(max_dev([ref[18]], [ref[20]]), 1e-6)
        self.assertGreater(max_dev([ref[19]], [ref[20]]), 1.0)


class Convergence(unittest.TestCase):
    """The service's integrators converge to the reference at their orders."""

    def section_error(self, d, integrator, ref):
        spec = dict(harness.SPEC, integrator=integrator)
        _, _, doc = d.submit(spec)
        self.assertEqual(d.wait_final(doc["id"], 60)["status"], "done")
        st, _, r = d.json("GET", "/v1/jobs/%s/result" % doc["id"])
        self.assertEqual(st, 200)
        self.assertEqual(len(r["poincare"]), len(ref))
        return max_dev(r["poincare"], ref), r

    def test_orders(self):
        d = harness.Daemon(self, workers=2).start()
        params = dict(harness.PAPER_MODEL)
        ref = getattr(Accuracy, "reference", None) or \
            reference_section(params, harness.SPEC["initial"], 20, 400)
        T = harness.T_PERIOD
        # rk4: halving h divides the error by about 2^4
        e1, r1 = self.section_error(d, {"method": "rk4", "h": T / 1000}, ref)
        e2, r2 = self.section_error(d, {"method": "rk4", "h": T / 2000}, ref)
        order = math.log2(e1 / e2)
        print("\n  rk4: h = T/1000 error %.3e, T/2000 error %.3e, observed order %.2f"
              % (e1, e2, order))
        self.assertEqual(r1["accuracy"]["method"], "rk4")
        self.assertTrue(3.5 < order < 4.6, "rk4 observed order %.2f" % order)
        self.assertEqual(r2["cost"]["steps"], 40000, "h = T/2000 over 20 T is 40000 steps")
        # dopri5: a tighter tolerance gives a smaller error, and the estimate covers it
        errs = []
        for rtol in (1e-8, 1e-12):
            e, r = self.section_error(d, {"method": "dopri5", "rtol": rtol,
                                          "atol": rtol * 1e-2}, ref)
            errs.append(e)
            print("  dopri5 rtol %.0e: error %.3e, error_estimate %.3e, %d steps"
                  % (rtol, e, r["accuracy"]["error_estimate"], r["cost"]["steps"]))
            self.assertGreaterEqual(r["accuracy"]["error_estimate"], e)
        self.assertLess(errs[1], errs[0] / 100)
        self.assertLess(errs[1], 1e-9)


RPLUS = [0.048136916199, 0.183213636404, 0.133947413728]


class Honesty(unittest.TestCase):
    """The accuracy blocks do not overclaim (issue 10), through the service (so every
    new field is validated against the served OpenAPI document)."""

    def result(self, d, spec, timeout=120):
        _, _, doc = d.submit(spec)
        final = d.wait_final(doc["id"], timeout)
        self.assertEqual(final["status"], "done", final)
        st, _, r = d.json("GET", "/v1/jobs/%s/result" % doc["id"])
        self.assertEqual(st, 200)
        return r

    def test_saturated_chaos_beyond_horizon(self):
        """The dashboard's fig8-chaos preset: its error saturates (0.23 rad) without
        exponential growth over the prefix; flagged beyond a measured horizon."""
        d = harness.Daemon(self, workers=2).start()
        T = harness.T_PERIOD
        r = self.result(d, {"kind": "simulate", "model": {"gamma": 3.07}, "initial": RPLUS,
                            "transient": 300 * T, "t_end": 812 * T,
                            "integrator": {"method": "dop853", "rtol": 1e-9, "atol": 1e-11},
                            "output": {"max_points": 2}})
        g = r["accuracy"]["global"]
        print("\n  fig8-chaos: measured %.3g, horizon %.6g T (%s), beyond %s"
              % (g["measured"], g["predictability_horizon"] / T, g["horizon_basis"],
                 g["beyond_horizon"]))
        self.assertGreater(g["measured"], 0.1)
        self.assertEqual(g["extrapolation"], "linear")
        self.assertTrue(g["beyond_horizon"])
        self.assertEqual(g["horizon_basis"], "measured")
        self.assertLessEqual(g["predictability_horizon"], g["t_prefix"])
        self.assertIn("note", g)

    def test_periodic_lyapunov_against_shooting(self):
        """gamma 2.9, a rotating 1T orbit: the two largest exponents against ln|mu|/T of
        the multipliers of the service's shooting (an independent computation: Newton on
        the period map, eigenvalues of its monodromy) within 3 errors + |bias| + 1e-9
        (the shooting's multipliers at its default tolerances; the smallest, 7e-13, is
        below the eigenvalue solver's resolution next to 0.38 and not compared); the
        error free of the start-up (below 1e-9; 1e-4 with align_periods 0)."""
        d = harness.Daemon(self, workers=2).start()
        T = harness.T_PERIOD
        ly = self.result(d, {"kind": "lyapunov", "model": {"gamma": 2.9}, "initial": [1, 3, 0]})
        raw = self.result(d, {"kind": "lyapunov", "model": {"gamma": 2.9},
                              "initial": [1, 3, 0], "align_periods": 0})
        sh = self.result(d, {"kind": "ihb", "model": {"gamma": 2.9}, "q": 1,
                             "initial": [1, 3, 0], "method": "shooting"})
        self.assertEqual(ly["accuracy"]["align_periods"], 10)
        for i in range(2):
            re, im = sh["floquet_multipliers"][i]
            want = math.log(math.hypot(re, im)) / T
            lam, err, bias = ly["exponents"][i], ly["error"][i], ly["bias"][i]
            tol = 3 * err + abs(bias) + 1e-9
            print("  exponent %d: %.12f (error %.1e, bias %+.1e), shooting %.12f, "
                  "unaligned %.8f (error %.1e, bias %+.1e)" % (i, lam, err, bias, want,
                  raw["exponents"][i], raw["error"][i], raw["bias"][i]))
            self.assertLess(abs(lam - want), tol)
            self.assertLess(err, 1e-9)
            self.assertLess(abs(bias), 1e-9)
            # unaligned: the start-up is the bias, and it is the distance to the reference
            self.assertGreater(abs(raw["bias"][i]), 1e-5)
            self.assertLess(abs(raw["exponents"][i] - want - raw["bias"][i]),
                            0.1 * abs(raw["bias"][i]))


if __name__ == "__main__":
    harness.main()
