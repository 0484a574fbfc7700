#!/usr/bin/env python3
"""
test_service.py: the HTTP contract of API.md against a real daemon.

Submit, poll, result fields and structure; the cache (same spec, reordered keys, written
defaults, canonical spec: same id, 200 cached); 400 / 413 / 422 problems with their JSON
pointers; 404 and 409; ETag and 304; the list endpoint with filters and cursor paging;
CORS; /metrics as strict Prometheus text; /v1/openapi.json; --token.

    python3 tests/integration/test_service.py --gimbal build/it/gimbal
"""

import copy
import http.client
import json
import math
import os
import random
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402
from harness import SPEC, T_PERIOD, PAPER_MODEL  # noqa: E402

MAX_BODY = 1048576


def short_spec(t_end, **kw):
    s = {"kind": "simulate", "t_end": t_end,
         "integrator": {"method": "dopri5", "rtol": 1e-8, "atol": 1e-10}}
    s.update(kw)
    return s


def all_finite(v):
    if isinstance(v, bool):
        return True
    if isinstance(v, (int, float)):
        return math.isfinite(v)
    if isinstance(v, list):
        return all(all_finite(e) for e in v)
    if isinstance(v, dict):
        return all(all_finite(e) for e in v.values())
    return True


class Service(unittest.TestCase):
    """One daemon (2 workers, --max-body 1 MiB) shared by the tests of this class."""

    @classmethod
    def setUpClass(cls):
        cls.d = harness.Daemon(None, workers=2, extra=["--max-body", str(MAX_BODY)])
        cls.addClassCleanup(shutil.rmtree, cls.d.tmpdir, True)
        cls.addClassCleanup(cls.d._cleanup_for_test)
        cls.d.start()
        # The main spec, computed once for the tests that need a done job.
        st, hdr, doc = cls.d.submit(SPEC)
        cls.first = (st, hdr, doc)
        cls.main_id = doc["id"]
        cls.main_done = cls.d.wait_final(cls.main_id, timeout=60)

    def metrics(self):
        st, hdr, body = self.d.request("GET", "/metrics")
        self.assertEqual(st, 200)
        ctype = hdr.get("content-type", "")
        self.assertTrue(ctype.startswith("text/plain"), "metrics content-type %r" % ctype)
        return harness.parse_prometheus(body.decode("utf-8"))

    # --- submit, poll, result ---------------------------------------------------------

    def test_submit_202_location_status_document(self):
        st, hdr, doc = self.first
        self.assertEqual(st, 202, "first POST of a new spec: %r" % doc)
        harness.check_status_doc(self, doc, "POST response")
        self.assertEqual(hdr.get("location"), "/v1/jobs/" + doc["id"])
        self.assertEqual(doc["kind"], "simulate")
        self.assertFalse(doc["cached"])
        self.assertIn(doc["status"], ("queued", "running"))
        self.assertIsNone(doc["error"])
        self.assertTrue(doc["created_at"])
        self.assertRegex(doc["id"], r"^[0-9a-f]{64}$", "id: a hex SHA-256")
        # the canonical spec has the defaults written out
        spec = doc["spec"]
        self.assertEqual(spec["kind"], "simulate")
        for k in PAPER_MODEL:
            self.assertIn(k, spec["model"], "canonical spec lacks model/%s" % k)
        self.assertEqual(spec["model"]["gamma"], 2.7)
        self.assertEqual(spec["initial"], [1, 3, 0])
        self.assertEqual(spec["integrator"]["method"], "dopri5")

    def test_done_status_document(self):
        doc = self.main_done
        harness.check_status_doc(self, doc, "done job")
        self.assertEqual(doc["status"], "done", doc)
        self.assertEqual(doc["progress"], 1)
        self.assertFalse(doc["cached"])
        self.assertIsNone(doc["error"])
        self.assertTrue(doc["started_at"] and doc["finished_at"], doc)
        self.assertLessEqual(doc["created_at"], doc["started_at"])
        self.assertLessEqual(doc["started_at"], doc["finished_at"])

    def test_result_fields(self):
        st, hdr, body = self.d.request("GET", "/v1/jobs/%s/result" % self.main_id)
        self.assertEqual(st, 200, body[:300])
        self.assertEqual(hdr.get("content-type", "").split(";")[0], "application/json")
        r = json.loads(body)
        self.assertEqual(r["kind"], "simulate")
        for k in ("t", "x", "poincare", "poincare_t", "invariants", "accuracy", "cost"):
            self.assertIn(k, r)
        self.assertTrue(all_finite(r), "a non-finite number in the result")
        t, x = r["t"], r["x"]
        t_end = SPEC["t_end"]
        self.assertEqual(len(t), len(x))
        self.assertGreaterEqual(len(t), 2)
        self.assertLessEqual(len(x), SPEC["output"]["max_points"])
        for a, b in zip(t, t[1:]):
            self.assertLess(a, b, "t is not strictly ascending")
        self.assertGreaterEqual(t[0], 0)
        self.assertLessEqual(t[-1], t_end)
        self.assertAlmostEqual(t[0], 0, delta=1e-9)
        self.assertAlmostEqual(t[-1], t_end, delta=1e-9)
        for row in x:
            self.assertEqual(len(row), 3)
            for v in row:
                self.assertIsInstance(v, (int, float))
        self.assertEqual(x[0], [1, 3, 0], "the first sample is the initial state")
        # the stroboscopic section: the multiples n T in [0, t_end]
        pt, px = r["poincare_t"], r["poincare"]
        self.assertEqual(len(pt), len(px))
        # transient 0: n = 0 (the initial state) .. 20, both ends included
        self.assertEqual(len(pt), 21)
        self.assertEqual(px[0], [1, 3, 0])
        n0 = round(pt[0] / T_PERIOD)
        self.assertEqual(n0, 0)
        for i, (tt, row) in enumerate(zip(pt, px)):
            self.assertLess(abs(tt - (n0 + i) * T_PERIOD), 1e-9,
                            "poincare_t[%d] = %r is not %d T" % (i, tt, n0 + i))
            self.assertEqual(len(row), 3)
        self.assertLessEqual(pt[-1], t_end + 1e-9)
        self.assertGreaterEqual(pt[0], -1e-9)
        self.assertEqual(round(pt[-1] / T_PERIOD), 20)
        # accuracy and cost
        acc, cost = r["accuracy"], r["cost"]
        self.assertIsInstance(r["invariants"], dict)
        self.assertEqual(acc["method"], "dopri5")
        for k in ("tolerance", "error_estimate"):
            self.assertIn(k, acc)
        for k in ("wall_s", "rhs_evals", "steps"):
            self.assertIn(k, cost)
            self.assertGreaterEqual(cost[k], 0)
        self.assertGreater(cost["rhs_evals"], cost["steps"])
        print("\n  result: %d samples, %d section points (n = %d..%d), %d steps, %.3f s"
              % (len(t), len(pt), n0, n0 + len(pt) - 1, cost["steps"], cost["wall_s"]))

    def test_max_points_respected(self):
        spec = short_spec(300.0, output={"max_points": 17})
        _, _, doc = self.d.submit(spec)
        self.assertEqual(self.d.wait_final(doc["id"], 30)["status"], "done")
        st, _, r = self.d.json("GET", "/v1/jobs/%s/result" % doc["id"])
        self.assertEqual(st, 200)
        self.assertLessEqual(len(r["x"]), 17)
        self.assertGreaterEqual(len(r["x"]), 2)
        self.assertLessEqual(r["t"][-1], 300.0)
        self.assertEqual(len(r["t"]), len(r["x"]))

    def test_transient_and_fixed_step_section(self):
        # transient = 5 T + 1: the section starts at 6 T; the samples cover [transient, t_end]
        transient = 5 * T_PERIOD + 1.0
        spec = short_spec(20 * T_PERIOD, transient=transient, output={"max_points": 50})
        _, _, doc = self.d.submit(spec)
        self.assertEqual(self.d.wait_final(doc["id"], 30)["status"], "done")
        st, _, r = self.d.json("GET", "/v1/jobs/%s/result" % doc["id"])
        self.assertEqual(st, 200)
        n = [round(t / T_PERIOD) for t in r["poincare_t"]]
        self.assertEqual(n, list(range(6, 21)))
        for t, k in zip(r["poincare_t"], n):
            self.assertLess(abs(t - k * T_PERIOD), 1e-9)
        self.assertAlmostEqual(r["t"][0], transient, delta=1e-9)
        self.assertAlmostEqual(r["t"][-1], 20 * T_PERIOD, delta=1e-9)
        self.assertLessEqual(len(r["t"]), 50)
        # rk4 with a step that does not divide T still lands on n T
        spec = {"kind": "simulate", "t_end": 3 * T_PERIOD + 0.5,
                "integrator": {"method": "rk4", "h": 0.07}}
        _, _, doc = self.d.submit(spec)
        self.assertEqual(self.d.wait_final(doc["id"], 30)["status"], "done")
        st, _, r = self.d.json("GET", "/v1/jobs/%s/result" % doc["id"])
        self.assertEqual(st, 200)
        self.assertEqual(r["accuracy"]["method"], "rk4")
        self.assertEqual(len(r["poincare_t"]), 4)
        for k, t in enumerate(r["poincare_t"]):
            self.assertLess(abs(t - k * T_PERIOD), 1e-9)
        self.assertTrue(all_finite(r))

    def test_concurrent_identical_submissions_run_once(self):
        import threading
        spec = harness.long_spec(900.0)              # about a second
        before = self.metrics()
        out = []

        def post():
            out.append(self.d.json("POST", "/v1/jobs", spec))

        threads = [threading.Thread(target=post) for _ in range(8)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(30)
        self.assertEqual(len(out), 8)
        ids = {doc["id"] for st, _, doc in out}
        self.assertEqual(len(ids), 1, "one spec, several ids")
        for st, _, doc in out:
            self.assertIn(st, (200, 202), doc)
        job = ids.pop()
        self.assertEqual(self.d.wait_final(job, 60)["status"], "done")
        after = self.metrics()
        name = "gimbal_jobs_completed_total"
        if name in after["types"]:
            runs = (harness.metric(after, name, status="done")
                    - harness.metric(before, name, status="done"))
            self.assertEqual(runs, 1, "8 identical submissions ran %r times" % runs)

    def test_failed_job(self):
        # valid spec, but the integration blows up (x1 = 1e5 with a coarse fixed step)
        spec = {"kind": "simulate", "initial": [1e5, 3.0, 0.0], "t_end": 100.0,
                "integrator": {"method": "rk4", "h": 0.5}}
        st, _, doc = self.d.submit(spec)
        final = self.d.wait_final(doc["id"], 30)
        self.assertEqual(final["status"], "failed", final)
        err = final["error"]
        self.assertIsInstance(err, dict, final)
        for k in ("type", "title", "status", "detail"):
            self.assertIn(k, err)
        st, hdr, body = self.d.request("GET", "/v1/jobs/%s/result" % doc["id"])
        p = harness.check_problem(self, st, hdr, body, 409, what="result of a failed job")
        self.assertIn("failed", json.dumps(p))
        st, hdr, events, took = self.d.events(doc["id"], timeout=10)
        self.assertEqual(st, 200)
        self.assertEqual(events[-1][0], "end")
        self.assertEqual(json.loads(events[-1][1])["status"], "failed")
        self.assertGreaterEqual(harness.metric(self.metrics(), "gimbal_jobs", status="failed"), 1)

    def test_stalled_and_truncated_clients(self):
        # a client that stops mid-body must not hold up the others
        import socket
        stalled = socket.create_connection((self.d.host, self.d.port), timeout=10)
        self.addCleanup(stalled.close)
        stalled.sendall(b"POST /v1/jobs HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json"
                        b"\r\nContent-Length: 100\r\n\r\n{\"kind\":")
        half = socket.create_connection((self.d.host, self.d.port), timeout=10)
        self.addCleanup(half.close)
        half.sendall(b"GET /healthz HTTP/1.1\r\nHost")
        for _ in range(3):
            st, _, doc = self.d.json("GET", "/healthz", timeout=10)
            self.assertEqual((st, doc), (200, {"status": "ok"}))
        # a body cut short by the client closing
        for _ in range(5):
            c = socket.create_connection((self.d.host, self.d.port), timeout=10)
            c.sendall(b"POST /v1/jobs HTTP/1.1\r\nHost: localhost\r\nContent-Length: 1000\r\n\r\n"
                      b'{"kind":"simulate"')
            c.close()
        st, _, doc = self.d.json("GET", "/healthz", timeout=10)
        self.assertEqual((st, doc), (200, {"status": "ok"}))
        st, _, listed = self.d.json("GET", "/v1/jobs?limit=500")
        self.assertEqual(st, 200)

    def test_keep_alive(self):
        import http.client
        conn = http.client.HTTPConnection(self.d.host, self.d.port, timeout=10)
        try:
            for method, path, body in (("GET", "/healthz", None),
                                       ("POST", "/v1/jobs", json.dumps(SPEC)),
                                       ("GET", "/v1/jobs/%s/result" % self.main_id, None),
                                       ("GET", "/v1/jobs/" + "0" * 64, None),
                                       ("GET", "/healthz", None)):
                conn.request(method, path, body=body,
                             headers={"Content-Type": "application/json"} if body else {})
                resp = conn.getresponse()
                resp.read()
                self.assertIn(resp.status, (200, 404), "%s %s on a kept-alive connection"
                              % (method, path))
        finally:
            conn.close()

    def test_etag_304(self):
        path = "/v1/jobs/%s/result" % self.main_id
        st, hdr, body = self.d.request("GET", path)
        self.assertEqual(st, 200)
        etag = hdr.get("etag")
        self.assertTrue(etag, "result without ETag")
        st2, hdr2, body2 = self.d.request("GET", path)
        self.assertEqual(hdr2.get("etag"), etag, "ETag of an immutable result changed")
        self.assertEqual(body2, body, "result bytes changed between two GETs")
        st3, hdr3, body3 = self.d.request("GET", path, headers={"If-None-Match": etag})
        self.assertEqual(st3, 304)
        self.assertEqual(body3, b"")
        st4, _, body4 = self.d.request("GET", path, headers={"If-None-Match": '"other"'})
        self.assertEqual(st4, 200)
        self.assertEqual(body4, body)
        st6, _, _ = self.d.request("GET", path, headers={"If-None-Match": '"x", %s' % etag})
        self.assertEqual(st6, 304, "If-None-Match with a list of tags")
        st5, _, _ = self.d.request("GET", path, headers={"If-None-Match": "*"})
        self.assertEqual(st5, 304, "If-None-Match: * matches any current representation")

    # --- the cache --------------------------------------------------------------------

    def test_cached_resubmit(self):
        before = harness.metric(self.metrics(), "gimbal_cache_hits_total")
        self.assertIsNotNone(before, "no gimbal_cache_hits_total sample")
        st, hdr, doc = self.d.json("POST", "/v1/jobs", SPEC)
        self.assertEqual(st, 200, doc)
        harness.check_status_doc(self, doc)
        self.assertEqual(doc["id"], self.main_id)
        self.assertEqual(doc["status"], "done")
        self.assertTrue(doc["cached"])
        after = harness.metric(self.metrics(), "gimbal_cache_hits_total")
        self.assertGreaterEqual(after, before + 1, "cache-hit counter did not increase")
        # the same computation written differently: keys reordered, defaults written out,
        # numbers in other forms
        model = dict(PAPER_MODEL)
        model["gamma"] = 2.7
        same = {
            "output": {"max_points": 2000},
            "integrator": {"atol": 1e-12, "rtol": 1.0e-10, "method": "dopri5"},
            "t_end": 1.0471975511965977e3,
            "initial": [1, 3.0, 0],
            "transient": 0.0,
            "model": dict(sorted(model.items(), reverse=True)),
            "kind": "simulate",
        }
        st, _, doc = self.d.json("POST", "/v1/jobs", same)
        self.assertEqual(st, 200, doc)
        self.assertEqual(doc["id"], self.main_id, "same computation, different id")
        self.assertTrue(doc["cached"])
        # the canonical spec of the status document is itself a spec with the same id
        st, _, doc = self.d.json("POST", "/v1/jobs", self.main_done["spec"])
        self.assertEqual(st, 200, doc)
        self.assertEqual(doc["id"], self.main_id)
        # a different computation gets a different id
        other = copy.deepcopy(SPEC)
        other["model"]["gamma"] = 2.71
        st, _, doc = self.d.json("POST", "/v1/jobs", other)
        self.assertIn(st, (200, 202))
        self.assertNotEqual(doc["id"], self.main_id)
        self.d.request("DELETE", "/v1/jobs/" + doc["id"])
        self.d.wait_final(doc["id"], 30)

    def test_cached_resubmit_same_bytes(self):
        # A repeated cached POST is answered from the daemon's memory (server/hot.h): the
        # same bytes every time, counted as a cache hit, and only after the checks that
        # precede it (a text/plain POST of the same bytes is still 415).
        body = json.dumps(SPEC).encode()
        ctype = {"Content-Type": "application/json"}
        before = harness.metric(self.metrics(), "gimbal_cache_hits_total")
        answers = []
        for _ in range(3):
            st, hdr, got = self.d.request("POST", "/v1/jobs", body=body, headers=ctype)
            self.assertEqual(st, 200, got)
            self.assertIn("application/json", hdr.get("content-type", ""))
            answers.append(got)
        self.assertEqual(answers[0], answers[1])
        self.assertEqual(answers[1], answers[2])
        doc = json.loads(answers[2])
        harness.check_status_doc(self, doc)
        self.assertEqual((doc["id"], doc["status"], doc["cached"]), (self.main_id, "done", True))
        after = harness.metric(self.metrics(), "gimbal_cache_hits_total")
        self.assertGreaterEqual(after, before + 3, "each repeat is a cache hit")
        st, hdr, got = self.d.request("POST", "/v1/jobs", body=body,
                                      headers={"Content-Type": "text/plain"})
        harness.check_problem(self, st, hdr, got, 415, what="text/plain POST of a cached spec")
        # one byte more (a space) is another body with the same answer
        st, _, got = self.d.request("POST", "/v1/jobs", body=body + b" ", headers=ctype)
        self.assertEqual((st, json.loads(got)), (200, doc))

    def test_pending_resubmit_same_id(self):
        spec = harness.long_spec(5003.0)
        st1, _, a = self.d.submit(spec)
        st2, _, b = self.d.submit(spec)
        try:
            self.assertEqual(st1, 202)
            self.assertEqual(st2, 202, "resubmit of a queued/running job: %r" % b)
            self.assertEqual(a["id"], b["id"])
            self.assertIn(b["status"], ("queued", "running"))
            self.assertFalse(b["cached"])
            # 409 while not done
            st, hdr, body = self.d.request("GET", "/v1/jobs/%s/result" % a["id"])
            p = harness.check_problem(self, st, hdr, body, 409, what="result of a pending job")
            now = self.d.status(a["id"])["status"]
            self.assertTrue(any(w in json.dumps(p) for w in ("queued", "running")),
                            "the 409 does not give the job's status (%s): %r" % (now, p))
        finally:
            self.d.request("DELETE", "/v1/jobs/" + a["id"])
        self.assertEqual(self.d.wait_final(a["id"], 10)["status"], "cancelled")

    # --- errors -----------------------------------------------------------------------

    def post_raw(self, body, ctype="application/json"):
        return self.d.request("POST", "/v1/jobs", body, headers={"Content-Type": ctype})

    def test_400_not_json(self):
        for body in (b"not json", b"[1, 2, 3]", b'"simulate"', b"{", b"", b"null",
                     b'{"kind": "simulate", "kind": "simulate"}'):
            st, hdr, data = self.post_raw(body)
            harness.check_problem(self, st, hdr, data, 400, what="POST %r" % body)
        self.assertEqual(self.d.request("GET", "/healthz")[0], 200)

    def test_400_random_bytes(self):
        rnd = random.Random(20240611)
        for n in (1, 64, 4096, 65536):
            body = bytes(rnd.getrandbits(8) for _ in range(n))
            if body[:1] in (b"{", b"[", b" "):
                body = b"\xff" + body
            st, hdr, data = self.post_raw(body)
            harness.check_problem(self, st, hdr, data, 400, what="%d random bytes" % n)
        st, _, doc = self.d.json("GET", "/healthz")
        self.assertEqual((st, doc), (200, {"status": "ok"}))

    def test_400_deep_nesting_and_huge_numbers(self):
        for body in (b"[" * 200000, b'{"a":' * 100000, b'{"kind":"simulate","t_end":' +
                     b"9" * 5000 + b"}", b'{"kind":"simulate","t_end":1e400}'):
            st, hdr, data = self.post_raw(body)
            self.assertIn(st, (400, 422), "%r...: %d" % (body[:40], st))
            harness.check_problem(self, st, hdr, data, st, what="%r..." % body[:40])
        st, _, doc = self.d.json("GET", "/healthz")
        self.assertEqual((st, doc), (200, {"status": "ok"}))

    def test_413_content_length(self):
        body = b" " * (2 * 1024 * 1024)
        head = (b"POST /v1/jobs HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\n"
                b"Content-Length: %d\r\n\r\n" % len(body))
        chunks = [body[i:i + 65536] for i in range(0, len(body), 65536)]
        st, hdr, data, sent = self.d.raw(head, chunks)
        harness.check_problem(self, st, hdr, data, 413, what="2 MiB body")
        print("\n  413 after %d of %d body bytes sent" % (sent, len(body)))
        st, _, doc = self.d.json("GET", "/healthz")
        self.assertEqual((st, doc), (200, {"status": "ok"}))

    def test_413_chunked(self):
        head = (b"POST /v1/jobs HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\n"
                b"Transfer-Encoding: chunked\r\n\r\n")
        piece = b" " * 32768
        chunks = [b"%x\r\n%s\r\n" % (len(piece), piece)] * 64     # 2 MiB in total
        chunks.append(b"0\r\n\r\n")
        st, hdr, data, sent = self.d.raw(head, chunks)
        harness.check_problem(self, st, hdr, data, 413, what="chunked 2 MiB body")
        print("\n  chunked 413 after %d bytes sent" % sent)
        st, _, doc = self.d.json("GET", "/healthz")
        self.assertEqual((st, doc), (200, {"status": "ok"}))

    def test_body_under_limit_accepted(self):
        # a valid spec padded with whitespace to just under the limit is not "too large"
        spec = json.dumps(short_spec(51.0)).encode()
        body = spec + b" " * (MAX_BODY - 64 - len(spec))
        st, hdr, data = self.post_raw(body)
        self.assertIn(st, (200, 202), data[:300])
        doc = json.loads(data)
        self.assertEqual(self.d.wait_final(doc["id"], 30)["status"], "done")

    def test_chunked_valid_accepted(self):
        spec = json.dumps(short_spec(53.0)).encode()
        head = (b"POST /v1/jobs HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\n"
                b"Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n")
        half = len(spec) // 2
        chunks = [b"%x\r\n%s\r\n" % (len(p), p) for p in (spec[:half], spec[half:])]
        chunks.append(b"0\r\n\r\n")
        st, hdr, data, _ = self.d.raw(head, chunks)
        self.assertIn(st, (200, 202), data[:300])
        doc = json.loads(data)
        self.assertEqual(self.d.wait_final(doc["id"], 30)["status"], "done")

    def test_422_pointers(self):
        base = {"kind": "simulate"}
        cases = [
            (dict(base, foo=1), "/foo"),
            (dict(base, model={"gamma": "2.7"}), "/model/gamma"),
            (dict(base, model={"gamma": 2.7, "zeta": 1}), "/model/zeta"),
            (dict(base, initial=[1.0, "x", 0.0]), "/initial/1"),
            (dict(base, initial=[1.0, 3.0]), "/initial"),
            (dict(base, integrator={"method": "dopri5", "rtol": 0}), "/integrator/rtol"),
            (dict(base, integrator={"method": "euler"}), "/integrator/method"),
            (dict(base, t_end=-1), "/t_end"),
            (dict(base, model={"eta": 0}), "/model/eta"),
            (dict(base, output={"max_points": 1}), "/output/max_points"),
            (dict(base, transient=2000.0, t_end=1000.0), "/transient"),
            (dict(base, integrator={"method": "rk4", "h": -0.1}), "/integrator/h"),
            (dict(base, model=None), "/model"),
            (dict(base, t_end=True), "/t_end"),
            (dict(base, initial=[1, 2, 3, 4]), "/initial"),
            (dict(base, output={"max_points": 2.5}), "/output/max_points"),
            (dict(base, integrator={"method": "rk4", "rtol": 1e-3}), "/integrator/rtol"),
            (dict(base, model={"k1": -1}), "/model/k1"),
            ({"kind": 5}, "/kind"),
            ({"kind": "nonsense"}, "/kind"),
            ({"model": {"gamma": 2.7}}, "/kind"),
        ]
        for spec, pointer in cases:
            st, hdr, data = self.post_raw(json.dumps(spec).encode())
            harness.check_problem(self, st, hdr, data, 422, pointer,
                                  what="POST %s" % json.dumps(spec))
        # non-finite numbers are not JSON: 400 (or a 422 naming the field)
        st, hdr, data = self.post_raw(b'{"kind":"simulate","t_end":NaN}')
        self.assertIn(st, (400, 422), data)
        harness.check_problem(self, st, hdr, data, st)
        st, _, doc = self.d.json("GET", "/healthz")
        self.assertEqual((st, doc), (200, {"status": "ok"}))

    def test_404_unknown(self):
        unknown = "0" * 64
        for path in ("/v1/jobs/" + unknown, "/v1/jobs/%s/result" % unknown,
                     "/v1/jobs/%s/events" % unknown, "/v1/jobs/not-an-id"):
            st, hdr, data = self.d.request("GET", path)
            harness.check_problem(self, st, hdr, data, 404, what="GET " + path)
        st, hdr, data = self.d.request("DELETE", "/v1/jobs/" + unknown)
        harness.check_problem(self, st, hdr, data, 404, what="DELETE unknown id")

    # --- listing ----------------------------------------------------------------------

    def test_list_filters_and_paging(self):
        ids = []
        for t_end in (101.0, 102.0, 103.0):      # one after the other: distinct creation order
            _, _, doc = self.d.submit(short_spec(t_end))
            self.assertEqual(self.d.wait_final(doc["id"], 30)["status"], "done")
            ids.append(doc["id"])
        st, _, full = self.d.json("GET", "/v1/jobs?limit=100")
        self.assertEqual(st, 200, full)
        self.assertIn("jobs", full)
        self.assertIn("next_cursor", full)
        jobs = full["jobs"]
        for j in jobs:
            harness.check_status_doc(self, j, "list entry", with_spec=False)
        order = [j["id"] for j in jobs]
        self.assertEqual(len(order), len(set(order)), "duplicate jobs in the list")
        pos = [order.index(i) for i in ids]
        self.assertEqual(pos, sorted(pos, reverse=True), "not newest first: %r" % pos)
        created = [j["created_at"] for j in jobs]
        self.assertEqual(created, sorted(created, reverse=True), "not newest first")
        # ?status=done
        st, _, done = self.d.json("GET", "/v1/jobs?status=done&limit=100")
        self.assertEqual(st, 200)
        self.assertTrue(all(j["status"] == "done" for j in done["jobs"]))
        for i in ids:
            self.assertIn(i, [j["id"] for j in done["jobs"]])
        self.assertEqual([j["id"] for j in done["jobs"]],
                         [j["id"] for j in jobs if j["status"] == "done"])
        st, _, kind = self.d.json("GET", "/v1/jobs?kind=simulate&limit=100")
        self.assertEqual(st, 200)
        self.assertEqual([j["id"] for j in kind["jobs"]], order)
        # ?limit=1 and paging with the cursor gives the full list, in order, once each
        st, _, page = self.d.json("GET", "/v1/jobs?status=done&limit=1")
        self.assertEqual(st, 200)
        self.assertEqual(len(page["jobs"]), 1)
        self.assertTrue(page["next_cursor"], "limit=1 with more jobs: no next_cursor")
        paged = [page["jobs"][0]["id"]]
        cursor = page["next_cursor"]
        for _ in range(1000):
            if not cursor:
                break
            st, _, page = self.d.json("GET", "/v1/jobs?status=done&limit=1&cursor=%s" % cursor)
            self.assertEqual(st, 200, page)
            self.assertLessEqual(len(page["jobs"]), 1)
            paged += [j["id"] for j in page["jobs"]]
            cursor = page["next_cursor"]
        self.assertEqual(paged, [j["id"] for j in done["jobs"]])
        # bad query values are client errors
        for q in ("limit=0", "limit=abc", "status=nonsense", "cursor=%25%25", "kind=nonsense"):
            st, hdr, data = self.d.request("GET", "/v1/jobs?" + q)
            self.assertIn(st, (400, 422), "GET /v1/jobs?%s -> %d" % (q, st))
            harness.check_problem(self, st, hdr, data, st, what=q)

    # --- CORS, health, metrics, openapi -------------------------------------------------

    def test_cors_same_origin_only(self):
        # the default: no page of another origin may use the service
        st, hdr, data = self.d.request("OPTIONS", "/v1/jobs", headers={
            "Origin": "http://dashboard.example",
            "Access-Control-Request-Method": "POST",
            "Access-Control-Request-Headers": "content-type"})
        harness.check_problem(self, st, hdr, data, 403, what="foreign preflight")
        self.assertNotIn("access-control-allow-origin", hdr)
        for method, path in (("GET", "/healthz"), ("GET", "/v1/jobs"),
                             ("GET", "/v1/jobs/%s/result" % self.main_id)):
            st, hdr, data = self.d.request(method, path,
                                           headers={"Origin": "http://dashboard.example"})
            harness.check_problem(self, st, hdr, data, 403, what="%s %s cross-origin" % (method, path))
            self.assertNotIn("access-control-allow-origin", hdr)
            self.assertIn("--allow-origin", json.loads(data)["detail"])
        # a cross-origin "simple" POST (text/plain: no preflight) runs nothing
        st, _, before = self.d.json("GET", "/v1/jobs?limit=500")
        st, hdr, data = self.d.request("POST", "/v1/jobs", json.dumps(short_spec(77.0)),
                                       headers={"Origin": "http://evil.example",
                                                "Content-Type": "text/plain"})
        harness.check_problem(self, st, hdr, data, 403, what="cross-origin text/plain POST")
        # the page's own origin (what a browser sends on a same-origin POST) is served
        own = "http://%s:%d" % (self.d.host, self.d.port)
        st, hdr, doc = self.d.json("GET", "/v1/jobs", headers={"Origin": own})
        self.assertEqual(st, 200, doc)
        self.assertNotIn("access-control-allow-origin", hdr)
        # job specs are JSON: anything else is refused, from anywhere
        for ctype in ("text/plain", "application/x-www-form-urlencoded", "multipart/form-data",
                      None, "application/jsonx"):
            h = {"Content-Type": ctype} if ctype else {}
            conn = http.client.HTTPConnection(self.d.host, self.d.port, timeout=30)
            try:
                conn.putrequest("POST", "/v1/jobs")
                body = json.dumps(short_spec(78.0)).encode()
                for k, v in h.items():
                    conn.putheader(k, v)
                conn.putheader("Content-Length", str(len(body)))
                conn.endheaders(body)
                resp = conn.getresponse()
                data = resp.read()
                hdr = {k.lower(): v for k, v in resp.getheaders()}
            finally:
                conn.close()
            harness.check_problem(self, resp.status, hdr, data, 415, what="POST as %r" % ctype)
        accepted = set()
        for ctype in ("application/json; charset=utf-8", "application/problem+json",
                      "Application/JSON"):
            st, _, doc = self.d.json("POST", "/v1/jobs", short_spec(50.0),
                                     headers={"Content-Type": ctype})
            self.assertIn(st, (200, 202), "%r -> %d %r" % (ctype, st, doc))
            accepted.add(doc["id"])
        st, _, after = self.d.json("GET", "/v1/jobs?limit=500")
        self.assertFalse({j["id"] for j in after["jobs"]} - {j["id"] for j in before["jobs"]} -
                         accepted, "a refused POST created a job")

    def test_host_header(self):
        # DNS rebinding: a name that is not this server's is refused; IP literals and
        # localhost are served
        for host in ("evil.example", "evil.example:%d" % self.d.port, "127.0.0.1.evil.example",
                     "localhost:x", "[::1"):
            st, hdr, data = self.d.request("GET", "/v1/jobs", headers={"Host": host})
            harness.check_problem(self, st, hdr, data, 421, what="Host %s" % host)
        for host in ("127.0.0.1:%d" % self.d.port, "localhost:%d" % self.d.port, "LOCALHOST",
                     "10.1.2.3:80", "[::1]:%d" % self.d.port, "localhost."):
            st, _, doc = self.d.json("GET", "/healthz", headers={"Host": host})
            self.assertEqual(st, 200, "Host %s -> %d" % (host, st))

    def test_strict_http(self):
        def raw(data):
            s = socket.create_connection((self.d.host, self.d.port), timeout=10)
            try:
                s.sendall(data)
                out = b""
                while True:
                    chunk = s.recv(65536)
                    if not chunk:
                        break
                    out += chunk
                    if b"\r\n\r\n" in out:
                        head, _, rest = out.partition(b"\r\n\r\n")
                        m = re.search(rb"(?i)content-length: *(\d+)", head)
                        if m and len(rest) >= int(m.group(1)):
                            break
            finally:
                s.close()
            return out
        cases = [
            (b"GET /app.js%00.html HTTP/1.1\r\nHost: localhost\r\n\r\n", "encoded NUL"),
            (b"GET /v1/jobs%00/../x HTTP/1.1\r\nHost: localhost\r\n\r\n", "encoded NUL"),
            (b"GET /v1/jobs%ff HTTP/1.1\r\nHost: localhost\r\n\r\n", "not UTF-8"),
            (b"GET /v1/jobs%C0%AF HTTP/1.1\r\nHost: localhost\r\n\r\n", "not UTF-8"),
            (b"GET /v1/jobs%E0%80%AF HTTP/1.1\r\nHost: localhost\r\n\r\n", "overlong"),
            (b"GET /v1/jobs%ED%A0%80 HTTP/1.1\r\nHost: localhost\r\n\r\n", "surrogate"),
            (b"GET /v1/jobs%E2%82 HTTP/1.1\r\nHost: localhost\r\n\r\n", "truncated"),
            (b"GET /v1/jobs%zz HTTP/1.1\r\nHost: localhost\r\n\r\n", "two hex digits"),
            (b"GET /v1/jobs?status=%00done HTTP/1.1\r\nHost: localhost\r\n\r\n", "encoded NUL"),
            (b"GET /healthz HTTP/1.1\r\n\r\n", "Host header"),
            (b"GET /healthz HTTP/1.1\r\nHost: a\r\nHost: b\r\n\r\n", "2 Host headers"),
            (b"POST /v1/jobs HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\n"
             b"Content-Length: 5\r\nContent-Length: 6\r\n\r\n{\"a\":1}", "different values"),
            (b"POST /v1/jobs HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\n"
             b"Content-Length: 7\r\nTransfer-Encoding: chunked\r\n\r\n{\"a\":1}", "Transfer-Encoding"),
        ]
        for req, why in cases:
            out = raw(req)
            head, _, body = out.partition(b"\r\n\r\n")
            self.assertTrue(head.startswith(b"HTTP/1.1 400"), "%r -> %r" % (req, head[:80]))
            self.assertIn(why, json.loads(body)["detail"], req)
        # HTTP/1.0 needs no Host; a clean UTF-8 path is routed as usual
        self.assertTrue(raw(b"GET /healthz HTTP/1.0\r\n\r\n").startswith(b"HTTP/1.1 200"))
        self.assertTrue(raw(b"GET /v1/%C3%A9 HTTP/1.1\r\nHost: localhost\r\n\r\n")
                        .startswith(b"HTTP/1.1 404"))

    def test_healthz(self):
        st, hdr, doc = self.d.json("GET", "/healthz")
        self.assertEqual((st, doc), (200, {"status": "ok"}))
        self.assertEqual(hdr.get("content-type", "").split(";")[0], "application/json")

    def test_dashboard(self):
        st, hdr, body = self.d.request("GET", "/")
        self.assertEqual(st, 200)
        self.assertEqual(hdr.get("content-type", "").split(";")[0], "text/html")
        self.assertIn(b"<html", body.lower())

    def test_metrics(self):
        m = self.metrics()
        types = m["types"]
        self.assertEqual(types.get("gimbal_queue_depth"), "gauge")
        self.assertEqual(types.get("gimbal_cache_hits_total"), "counter")
        self.assertIn("gimbal_jobs", types)
        self.assertIsNotNone(harness.metric(m, "gimbal_queue_depth"))
        self.assertGreaterEqual(harness.metric(m, "gimbal_queue_depth"), 0)
        statuses = {l.get("status") for n, l, v in m["samples"] if n == "gimbal_jobs"}
        for s in ("queued", "running", "done", "failed", "cancelled"):
            self.assertIn(s, statuses, "gimbal_jobs{status=%r} missing" % s)
        self.assertGreaterEqual(harness.metric(m, "gimbal_jobs", status="done"), 1)

    def test_openapi(self):
        st, hdr, doc = self.d.json("GET", "/v1/openapi.json")
        self.assertEqual(st, 200)
        self.assertEqual(hdr.get("content-type", "").split(";")[0], "application/json")
        self.assertTrue(str(doc.get("openapi", "")).startswith("3"), doc.get("openapi"))
        self.assertIn("info", doc)
        self.assertIn("/v1/jobs", doc["paths"])
        self.assertIn("post", doc["paths"]["/v1/jobs"])
        self.assertIn("get", doc["paths"]["/v1/jobs"])
        # every route of API.md is described
        want = {"/v1/jobs": ("get", "post"), "/v1/jobs/{id}": ("get", "delete"),
                "/v1/jobs/{id}/result": ("get",), "/v1/jobs/{id}/events": ("get",),
                "/healthz": ("get",), "/metrics": ("get",), "/v1/openapi.json": ("get",)}
        for path, methods in want.items():
            self.assertIn(path, doc["paths"])
            for m in methods:
                self.assertIn(m, doc["paths"][path], "%s %s not described" % (m, path))
                self.assertIn("responses", doc["paths"][path][m])
        # every internal $ref resolves
        refs = []

        def walk(v):
            if isinstance(v, dict):
                for k, e in v.items():
                    if k == "$ref" and isinstance(e, str):
                        refs.append(e)
                    else:
                        walk(e)
            elif isinstance(v, list):
                for e in v:
                    walk(e)

        walk(doc)
        for ref in refs:
            self.assertTrue(ref.startswith("#/"), "external $ref %r" % ref)
            node = doc
            for part in ref[2:].split("/"):
                part = part.replace("~1", "/").replace("~0", "~")
                self.assertIn(part, node, "unresolved $ref %r" % ref)
                node = node[part]

    def test_unknown_route_and_method(self):
        st, hdr, data = self.d.request("GET", "/v1/nothing-here")
        harness.check_problem(self, st, hdr, data, 404, what="unknown route")
        st, hdr, data = self.d.request("PUT", "/v1/jobs", b"{}")
        harness.check_problem(self, st, hdr, data, 405, what="PUT /v1/jobs")
        self.assertIn("POST", hdr.get("allow", "").upper())


class QueueFull(unittest.TestCase):
    def test_503_retry_after(self):
        d = harness.Daemon(self, workers=1, extra=["--max-queue", "1"]).start()
        _, _, done = d.submit(short_spec(60.0))
        self.assertEqual(d.wait_final(done["id"], 30)["status"], "done")
        _, _, a = d.submit(harness.long_spec(5000.0))
        d.wait_running(a["id"])
        st, _, b = d.submit(harness.long_spec(5001.0))
        self.assertEqual(st, 202, "one queued job fits a queue of one")
        self.assertEqual(b["status"], "queued")
        spec_c = harness.long_spec(5002.0)
        st, hdr, data = d.request("POST", "/v1/jobs", spec_c)
        harness.check_problem(self, st, hdr, data, 503, what="POST to a full queue")
        self.assertIn("retry-after", hdr)
        self.assertRegex(hdr["retry-after"].strip(), r"^\d+$", "Retry-After in seconds")
        # the refused job was not stored
        _, _, listed = d.json("GET", "/v1/jobs?limit=100")
        self.assertEqual(sorted(j["id"] for j in listed["jobs"]),
                         sorted([done["id"], a["id"], b["id"]]))
        # with the queue full, what needs no place in it is still answered
        st, _, again = d.submit(short_spec(60.0), expect=None)
        self.assertEqual((st, again.get("cached")), (200, True), "cached spec while full")
        st, _, again = d.submit(harness.long_spec(5001.0), expect=None)
        self.assertEqual((st, again.get("id")), (202, b["id"]), "queued spec while full")
        st, _, again = d.submit(harness.long_spec(5000.0), expect=None)
        self.assertEqual((st, again.get("id")), (202, a["id"]), "running spec while full")
        # cancelling the queued job frees its place
        d.request("DELETE", "/v1/jobs/" + b["id"])
        self.assertEqual(d.wait_final(b["id"], 5)["status"], "cancelled")
        st, _, c = d.submit(spec_c)
        self.assertEqual(st, 202, c)
        for j in (a, c):
            d.request("DELETE", "/v1/jobs/" + j["id"])


class Token(unittest.TestCase):
    def test_token(self):
        d = harness.Daemon(self, workers=1, extra=["--token", "s3cret"]).start()
        for hdrs in ({}, {"Authorization": "Bearer wrong"}, {"Authorization": "s3cret"},
                     {"Authorization": "Basic czNjcmV0"}):
            st, hdr, data = d.request("GET", "/v1/jobs", headers=hdrs)
            harness.check_problem(self, st, hdr, data, 401, what="GET /v1/jobs %r" % hdrs)
            self.assertTrue(hdr.get("www-authenticate", "").lower().startswith("bearer"),
                            "401 without WWW-Authenticate: Bearer")
        st, hdr, data = d.request("POST", "/v1/jobs", short_spec(50.0))
        harness.check_problem(self, st, hdr, data, 401, what="POST without token")
        # only /v1 is guarded: liveness and the dashboard page stay open
        st, _, doc = d.json("GET", "/healthz")
        self.assertEqual((st, doc), (200, {"status": "ok"}))
        self.assertEqual(d.request("GET", "/")[0], 200)
        for path in ("/v1/openapi.json", "/v1/jobs/" + "0" * 64, "/v1/jobs/%s/events" % ("0" * 64)):
            st, hdr, data = d.request("GET", path)
            harness.check_problem(self, st, hdr, data, 401, what="GET %s without token" % path)
        ok = {"Authorization": "Bearer s3cret"}
        st, _, doc = d.json("GET", "/v1/jobs", headers=ok)
        self.assertEqual(st, 200)
        self.assertEqual(doc["jobs"], [], "the unauthorised POST created a job")
        st, _, doc = d.json("POST", "/v1/jobs", short_spec(50.0), headers=ok)
        self.assertEqual(st, 202, doc)

    def test_token_file_and_allowed_origin(self):
        tmp = tempfile.mkdtemp(prefix="gimbal-tok-")
        self.addCleanup(shutil.rmtree, tmp, True)
        path = os.path.join(tmp, "token")
        with open(path, "w") as f:
            f.write("t0k3n-from-a-file\n")
        os.chmod(path, 0o600)
        d = harness.Daemon(self, workers=1, extra=[
            "--token-file", path, "--allow-origin",
            "http://dashboard.example,http://other.example:8000"]).start()
        ok = {"Authorization": "Bearer t0k3n-from-a-file"}
        for hdrs in ({}, {"Authorization": "Bearer t0k3n-from-a-fil"},
                     {"Authorization": "Bearer t0k3n-from-a-file2"}):
            st, hdr, data = d.request("GET", "/v1/jobs", headers=hdrs)
            harness.check_problem(self, st, hdr, data, 401, what="GET /v1/jobs %r" % hdrs)
        st, _, doc = d.json("GET", "/v1/jobs", headers=ok)
        self.assertEqual(st, 200, doc)
        # the token is not on the command line, where every local user could read it
        with open("/proc/%d/cmdline" % d.proc.pid, "rb") as f:
            self.assertNotIn(b"t0k3n", f.read())
        # an allowed origin gets the CORS answers; a preflight carries no credentials
        for origin in ("http://dashboard.example", "http://other.example:8000"):
            st, hdr, _ = d.request("OPTIONS", "/v1/jobs", headers={
                "Origin": origin, "Access-Control-Request-Method": "POST",
                "Access-Control-Request-Headers": "authorization, content-type"})
            self.assertEqual(st, 204)
            self.assertEqual(hdr.get("access-control-allow-origin"), origin)
            self.assertIn("origin", hdr.get("vary", "").lower())
            methods = hdr.get("access-control-allow-methods", "").upper()
            for m in ("GET", "POST", "DELETE"):
                self.assertIn(m, methods)
            allow_h = hdr.get("access-control-allow-headers", "").lower()
            self.assertIn("content-type", allow_h)
            self.assertIn("authorization", allow_h)
            st, hdr, data = d.request("GET", "/v1/jobs", headers={"Origin": origin})
            harness.check_problem(self, st, hdr, data, 401, what="401 to an allowed origin")
            self.assertEqual(hdr.get("access-control-allow-origin"), origin,
                             "a 401 without CORS headers: the page cannot read why")
            st, hdr, _ = d.request("GET", "/v1/jobs", headers=dict(ok, Origin=origin))
            self.assertEqual((st, hdr.get("access-control-allow-origin")), (200, origin))
        st, hdr, data = d.request("GET", "/v1/jobs", headers=dict(ok, Origin="http://evil.example"))
        harness.check_problem(self, st, hdr, data, 403, what="an origin not in the list")
        # both ways of giving a token at once is a start-up error
        bad = harness.Daemon(self, workers=1, extra=["--token-file", path, "--token", "x"])
        proc = subprocess.run(bad.cmd(), capture_output=True, timeout=30)
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn(b"not both", proc.stderr + proc.stdout)
        proc = subprocess.run(harness.Daemon(self, workers=1, extra=[
            "--token-file", os.path.join(tmp, "missing")]).cmd(), capture_output=True, timeout=30)
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn(b"cannot open", proc.stderr + proc.stdout)


class Connections(unittest.TestCase):
    def test_trickle_is_cut_at_the_deadline(self):
        d = harness.Daemon(self, workers=1, extra=["--request-deadline", "2"]).start()
        s = socket.create_connection((d.host, d.port), timeout=10)
        t0 = time.monotonic()
        closed = None
        try:
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: localhost\r\n")
            for _ in range(20):
                time.sleep(0.5)
                try:
                    s.sendall(b"X-Slow: 1\r\n")
                    s.settimeout(0.01)
                    if s.recv(1) == b"":
                        closed = time.monotonic() - t0
                        break
                except socket.timeout:
                    pass
                except OSError:
                    closed = time.monotonic() - t0
                    break
                finally:
                    s.settimeout(10)
        finally:
            s.close()
        self.assertIsNotNone(closed, "a request trickling for 10 s was never cut")
        self.assertGreater(closed, 1.5)
        self.assertLess(closed, 6.0)
        # the daemon serves on
        st, _, doc = d.json("GET", "/healthz")
        self.assertEqual((st, doc), (200, {"status": "ok"}))

    @staticmethod
    def _served(d, source="127.0.0.1"):
        """A GET /healthz on a new connection from source: the answer's first bytes, or
        b"" when the connection was closed without one."""
        s = socket.create_connection((d.host, d.port), timeout=10, source_address=(source, 0))
        try:
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: localhost\r\n\r\n")
            try:
                return s.recv(100)
            except OSError:
                return b""
        finally:
            s.close()

    @staticmethod
    def _closed(s):
        """1 when the daemon has closed s (an idle connection), else 0. Called after an
        answer to the newcomer: a room-making close comes before it (at the newcomer's
        accept), and its EOF is at once in s."""
        s.settimeout(0.2)
        try:
            return 1 if s.recv(1) == b"" else 0
        except socket.timeout:
            return 0
        except OSError:
            return 1

    def test_idle_connections_give_way(self):
        # Every local client is 127.0.0.1: what tells them apart is use. One address
        # holding its 4 connections idle gives the longest idle one up to its fifth;
        # holding 4 with requests in progress (a head in, the body still to come), its
        # fifth is refused; another address (127.0.0.2) is served meanwhile.
        d = harness.Daemon(self, workers=1, extra=["--max-connections", "16",
                                                   "--max-connections-per-client", "4"]).start()
        held = [socket.create_connection((d.host, d.port), timeout=10) for _ in range(4)]
        try:
            time.sleep(0.2)
            got = self._served(d)
            self.assertTrue(got.startswith(b"HTTP/1.1 200"), got)
            self.assertEqual(self._closed(held[0]), 1, "the longest idle one was not closed")
            self.assertEqual(sum(self._closed(h) for h in held[1:]), 0, "more than one closed")
        finally:
            for h in held:
                h.close()
        time.sleep(0.2)
        busy = []
        try:
            for _ in range(4):
                s = socket.create_connection((d.host, d.port), timeout=10)
                s.sendall(b"POST /v1/jobs HTTP/1.1\r\nHost: localhost\r\nContent-Type: "
                          b"application/json\r\nContent-Length: 100\r\n\r\n{")
                busy.append(s)
            time.sleep(0.3)
            self.assertEqual(self._served(d), b"",
                             "a fifth connection beside 4 requests in progress was served")
            self.assertEqual(sum(self._closed(h) for h in busy), 0,
                             "a connection with a request in progress was closed for room")
            got = self._served(d, "127.0.0.2")
            self.assertTrue(got.startswith(b"HTTP/1.1 200"), "another address: %r" % got)
        finally:
            for h in busy:
                h.close()
        time.sleep(0.2)
        st, _, doc = d.json("GET", "/healthz")
        self.assertEqual((st, doc), (200, {"status": "ok"}))

    def test_idle_connections_leave_room_in_the_total(self):
        # 16 connections at most; from 14 open (16 - 16/8) on, a new one closes the
        # longest idle of any address: 13 idle from 127.0.0.2..5 (4, 4, 4, 1), then a
        # newcomer from 127.0.0.9 is served and the first of the 13 alone is closed.
        d = harness.Daemon(self, workers=1, extra=["--max-connections", "16",
                                                   "--max-connections-per-client", "4"]).start()
        held = []
        try:
            for a in (2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5):
                held.append(socket.create_connection((d.host, d.port), timeout=10,
                                                     source_address=("127.0.0.%d" % a, 0)))
                time.sleep(0.02)
            time.sleep(0.2)
            got = self._served(d, "127.0.0.9")
            self.assertTrue(got.startswith(b"HTTP/1.1 200"), got)
            closed = [self._closed(h) for h in held]
            self.assertEqual(closed, [1] + [0] * 12, "the longest idle one alone is closed")
        finally:
            for h in held:
                h.close()


if __name__ == "__main__":
    harness.main()
