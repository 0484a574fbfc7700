#!/usr/bin/env python3
"""
test_cancel.py: DELETE /v1/jobs/{id}.

A running job ends `cancelled` soon after the DELETE (asserted within 2 s; the latency is
printed); a queued job is cancelled at once and its worker-mate keeps running; the result
of a cancelled job is 409; resubmitting a cancelled spec queues it again (202) and it
then runs to `done`. The jobs that used to run on for minutes after a DELETE or a
SIGTERM (issue 16): ihb at the size limit (harmonics 2048: the guess, the assembly and
the blocked LU of 8194 unknowns) and the shooting method at q = 64 end `cancelled`
within 2 s of the DELETE and show progress > 0 within a few seconds; so do Hill's stage at
256 harmonics and a continuation on the IHB equations; SIGTERM with both
running exits 0 within 2 s (each latency printed; the goal is 100 ms, the margin is for a
loaded 2-core machine).

    python3 tests/integration/test_cancel.py --gimbal build/it/gimbal
"""

import json
import os
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402


class Cancel(unittest.TestCase):
    def test_cancel_running(self):
        d = harness.Daemon(self, workers=2).start()
        _, _, doc = d.submit(harness.long_spec(5000.0))
        job = doc["id"]
        run = d.wait_running(job)
        self.assertEqual(run["status"], "running")
        # the status document follows the progress of the running job
        run = d.wait_until(job, lambda s: s["progress"] > 0, 10, "progress > 0")
        self.assertEqual(run["status"], "running")
        self.assertLess(run["progress"], 1)
        t0 = time.monotonic()
        st, hdr, body = d.request("DELETE", "/v1/jobs/" + job)
        t_resp = time.monotonic() - t0
        self.assertIn(st, (200, 202, 204), body)
        final = d.wait_final(job, timeout=5)
        latency = time.monotonic() - t0
        print("\n  DELETE answered in %.1f ms; job cancelled after %.1f ms"
              % (1e3 * t_resp, 1e3 * latency))
        self.assertEqual(final["status"], "cancelled", final)
        self.assertLess(latency, 2.0)
        self.assertTrue(final["finished_at"], final)
        st, hdr, body = d.request("GET", "/v1/jobs/%s/result" % job)
        p = harness.check_problem(self, st, hdr, body, 409, what="result of a cancelled job")
        self.assertIn("cancelled", json.dumps(p), "the 409 does not say the job is cancelled")
        # DELETE of a job already cancelled changes nothing
        st, _, _ = d.request("DELETE", "/v1/jobs/" + job)
        self.assertIn(st, (200, 202, 204, 409))
        self.assertEqual(d.status(job)["status"], "cancelled")
        # the worker is free again: a short job completes
        _, _, doc = d.submit({"kind": "simulate", "t_end": 60.0})
        self.assertEqual(d.wait_final(doc["id"], 30)["status"], "done")

    def test_cancel_queued_and_resubmit(self):
        d = harness.Daemon(self, workers=1).start()
        _, _, a = d.submit(harness.long_spec(5000.0))
        behind = harness.long_spec(400.0)          # 2e6 RK4 steps: short once it runs
        st, _, b = d.submit(behind)
        self.assertEqual(st, 202)
        d.wait_running(a["id"])
        self.assertEqual(d.status(b["id"])["status"], "queued", "one worker, one job ahead")
        m0 = harness.parse_prometheus(d.request("GET", "/metrics")[2].decode())
        self.assertGreaterEqual(harness.metric(m0, "gimbal_queue_depth"), 1)
        t0 = time.monotonic()
        st, _, body = d.request("DELETE", "/v1/jobs/" + b["id"])
        self.assertIn(st, (200, 202, 204), body)
        doc = d.status(b["id"])
        print("\n  queued job: status %r %.1f ms after the DELETE"
              % (doc["status"], 1e3 * (time.monotonic() - t0)))
        self.assertEqual(doc["status"], "cancelled", "a queued job is cancelled at once")
        self.assertEqual(d.status(a["id"])["status"], "running",
                         "cancelling the queued job disturbed the running one")
        # resubmit the cancelled spec: queued again, same id
        st, hdr, again = d.submit(behind)
        self.assertEqual(st, 202, again)
        self.assertEqual(again["id"], b["id"])
        self.assertIn(again["status"], ("queued", "running"))
        self.assertFalse(again["cached"])
        self.assertEqual(hdr.get("location"), "/v1/jobs/" + b["id"])
        # let it run: cancel the long one ahead of it
        d.request("DELETE", "/v1/jobs/" + a["id"])
        self.assertEqual(d.wait_final(a["id"], 5)["status"], "cancelled")
        done = d.wait_final(b["id"], 60)
        self.assertEqual(done["status"], "done", done)
        self.assertIsNone(done["error"])
        st, _, r = d.json("GET", "/v1/jobs/%s/result" % b["id"])
        self.assertEqual(st, 200)
        self.assertEqual(r["kind"], "simulate")
        m = harness.parse_prometheus(d.request("GET", "/metrics")[2].decode())
        self.assertEqual(harness.metric(m, "gimbal_queue_depth"), 0)
        self.assertGreaterEqual(harness.metric(m, "gimbal_jobs", status="cancelled"), 1)

    def test_two_workers_run_two_jobs(self):
        d = harness.Daemon(self, workers=2).start()
        _, _, a = d.submit(harness.long_spec(5000.0))
        _, _, b = d.submit(harness.long_spec(5001.0))
        d.wait_running(a["id"])
        d.wait_running(b["id"])
        both = [d.status(j["id"])["status"] for j in (a, b)]
        self.assertEqual(both, ["running", "running"], "--workers 2 runs two jobs at once")
        for j in (a, b):
            d.request("DELETE", "/v1/jobs/" + j["id"])
        for j in (a, b):
            self.assertEqual(d.wait_final(j["id"], 5)["status"], "cancelled")

    def test_cancel_done_job_is_conflict(self):
        d = harness.Daemon(self, workers=1).start()
        _, _, doc = d.submit({"kind": "simulate", "t_end": 60.0})
        self.assertEqual(d.wait_final(doc["id"], 30)["status"], "done")
        # API.md leaves the answer open (409 is the natural one); the job must stay done
        st, hdr, body = d.request("DELETE", "/v1/jobs/" + doc["id"])
        self.assertIn(st, (200, 204, 409), body)
        if st == 409:
            harness.check_problem(self, st, hdr, body, 409, what="DELETE of a done job")
        self.assertEqual(d.status(doc["id"])["status"], "done")
        self.assertEqual(d.request("GET", "/v1/jobs/%s/result" % doc["id"])[0], 200)

    BIG = ({"kind": "ihb", "harmonics": 2048},
           {"kind": "ihb", "method": "shooting", "q": 64})

    def test_cancel_big_ihb(self):
        d = harness.Daemon(self, workers=2).start()
        for spec in self.BIG:
            _, _, doc = d.submit(spec)
            job = doc["id"]
            d.wait_running(job)
            run = d.wait_until(job, lambda s: s["progress"] > 0, 10, "progress > 0")
            self.assertEqual(run["status"], "running", run)
            time.sleep(1.0)                        # well into its solve
            t0 = time.monotonic()
            st, _, body = d.request("DELETE", "/v1/jobs/" + job)
            self.assertIn(st, (200, 202, 204), body)
            final = d.wait_final(job, timeout=10)
            latency = time.monotonic() - t0
            print("\n  %s: cancelled %.1f ms after the DELETE (progress %.3g before)"
                  % (json.dumps(spec), 1e3 * latency, run["progress"]))
            self.assertEqual(final["status"], "cancelled", final)
            self.assertLess(latency, 2.0)

    def test_cancel_in_hill(self):
        # Hill's matrix at 256 harmonics (1539 x 1539): by Arnoldi, one cancellable LU and
        # its steps (the whole spectrum was one dgeev of seconds, deaf to a DELETE). The
        # solve's progress ends at the core's 0.85 (the job's 0.865), where Hill starts
        # and holds it.
        d = harness.Daemon(self, workers=1).start()
        spec = {"kind": "ihb", "harmonics": 256, "hill_harmonics": 256}
        _, _, doc = d.submit(spec)
        job = doc["id"]
        # On state, not time: the poll (every 10 ms) waits as long as the machine needs
        # (600 s: ASan on a loaded 2-core machine) for the stage at 0.865; what follows it
        # (the monodromy and the shooting refinement of the orbit) keeps
        # the job running, so a fast machine that passes Hill between two polls still
        # gets its DELETE in a running job (printed: in Hill when the job's progress is
        # 0.865, the core's 0.85 in the job's span 0.1 .. 1).
        run = d.wait_until(job, lambda s: s["status"] in harness.FINAL or
                           (s["status"] == "running" and s["progress"] >= 0.8649),
                           600, "progress 0.865 (Hill's stage)")
        self.assertEqual(run["status"], "running", run)
        t0 = time.monotonic()
        st, _, body = d.request("DELETE", "/v1/jobs/" + job)
        self.assertIn(st, (200, 202, 204), body)
        final = d.wait_final(job, timeout=60)
        latency = time.monotonic() - t0
        print("\n  %s: cancelled %.1f ms after the DELETE (progress %.3g before: %s)"
              % (json.dumps(spec), 1e3 * latency, run["progress"],
                 "in Hill" if run["progress"] <= 0.8651 else "after Hill"))
        self.assertEqual(final["status"], "cancelled", final)
        self.assertLess(latency, 2.0)

    def test_cancel_ihb_continuation(self):
        # A continuation on the IHB equations (N 128, up to 2000 points: minutes), the
        # DELETE once its progress is past 0.1 (the solution's part; the branch follows):
        # its assemblies, LUs and monodromies check between pieces (a 965 ms gap was seen
        # under load; measured since: <= 17 ms of CPU between two checks).
        d = harness.Daemon(self, workers=1).start()
        spec = {"kind": "ihb", "harmonics": 128, "model": {"gamma": 2.9},
                "initial": [-2, -3, -2],
                "continuation": {"from": 2.86, "to": 3.08, "on": "ihb",
                                 "max_points": 2000, "max_step": 0.002}}
        _, _, doc = d.submit(spec)
        job = doc["id"]
        run = d.wait_until(job, lambda s: s["status"] in harness.FINAL or
                           (s["status"] == "running" and s["progress"] > 0.1),
                           600, "progress > 0.1 (the branch)")
        self.assertEqual(run["status"], "running", run)
        t0 = time.monotonic()
        st, _, body = d.request("DELETE", "/v1/jobs/" + job)
        self.assertIn(st, (200, 202, 204), body)
        final = d.wait_final(job, timeout=60)
        latency = time.monotonic() - t0
        print("\n  ihb continuation on ihb: cancelled %.1f ms after the DELETE (progress "
              "%.3g before)" % (1e3 * latency, run["progress"]))
        self.assertEqual(final["status"], "cancelled", final)
        self.assertLess(latency, 2.0)

    def test_sigterm_big_ihb(self):
        d = harness.Daemon(self, workers=2).start()
        ids = [d.submit(spec)[2]["id"] for spec in self.BIG]
        for job in ids:
            d.wait_running(job)
        time.sleep(1.0)
        t0 = time.monotonic()
        rc = d.stop(timeout=10)
        took = time.monotonic() - t0
        print("\n  SIGTERM with ihb N 2048 and shooting q 64 running: exit %r after %.1f ms"
              % (rc, 1e3 * took))
        self.assertEqual(rc, 0)
        self.assertLess(took, 2.0)


if __name__ == "__main__":
    harness.main()
