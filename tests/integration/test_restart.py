#!/usr/bin/env python3
"""
test_restart.py: nothing accepted is lost.

- kill -9 with one job running and one queued behind it (--workers 1); a new daemon on
  the same database runs both to `done`;
- SIGTERM with a job running exits 0 promptly, and the job completes after a restart;
- a result the store has no room for (a full disk; here --store-max-bytes, which fails
  SQLite's writes with SQLITE_FULL exactly as a full disk does) fails its job with a 507
  store-full problem, the daemon goes on serving and running jobs that fit, the job is not
  rerun after a restart, and the store passes its integrity check;
- a long single-task job keeps a checkpoint of its state (--checkpoint-ms): kill -9 of
  the daemon once a checkpoint row is in the store, in an ihb continuation (on the
  shooting equations, and on the ihb equations) and in a long simulate run (error-targeted: taylor, companion, check, spectrum), and a restart goes on
  from it (the log says what it took over: flows or RHS evaluations made by the earlier
  attempt, > 0), the result is the same bytes as `gimbal run` but the cost block's times,
  and the row is gone once the job is done;
- results persist across a clean restart (GET result gives the same bytes, POST is
  cached); SIGTERM exits 0; `PRAGMA integrity_check` on the database is "ok" once the
  daemon has stopped.

    python3 tests/integration/test_restart.py --gimbal build/it/gimbal
"""

import json
import os
import re
import signal
import sqlite3
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

SHORT = {"kind": "simulate", "t_end": 200.0}


def integrity(tc, db):
    con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
    try:
        rows = con.execute("PRAGMA integrity_check").fetchall()
    finally:
        con.close()
    tc.assertEqual(rows, [("ok",)], "integrity_check of %s" % db)


class Restart(unittest.TestCase):
    def test_kill9_requeues_running_and_queued(self):
        d = harness.Daemon(self, workers=1).start()
        long_spec = harness.long_spec(1600.0)       # 8e6 RK4 steps
        _, _, a = d.submit(long_spec)
        _, _, b = d.submit(SHORT)
        d.wait_running(a["id"])
        self.assertEqual(d.status(b["id"])["status"], "queued")
        d.kill9()
        self.assertEqual(d.proc.returncode, -signal.SIGKILL)
        t0 = time.monotonic()
        d.start()
        fa = d.wait_final(a["id"], timeout=60)
        fb = d.wait_final(b["id"], timeout=60)
        print("\n  after kill -9: both jobs final %.2f s after the restart" % (time.monotonic() - t0))
        self.assertEqual(fa["status"], "done", fa)
        self.assertEqual(fb["status"], "done", fb)
        for j in (a, b):
            st, _, r = d.json("GET", "/v1/jobs/%s/result" % j["id"])
            self.assertEqual(st, 200)
            self.assertEqual(r["kind"], "simulate")
        # resubmitting after the restart is a cache hit, not a second run
        st, _, doc = d.submit(long_spec)
        self.assertEqual(st, 200)
        self.assertTrue(doc["cached"])
        self.assertEqual(d.stop(), 0)
        integrity(self, d.db)

    def test_sigterm_with_running_job(self):
        d = harness.Daemon(self, workers=1).start()
        _, _, a = d.submit(harness.long_spec(1400.0))
        d.wait_running(a["id"])
        t0 = time.monotonic()
        rc = d.stop(timeout=10)
        print("\n  SIGTERM with a running job: exit %r after %.2f s" % (rc, time.monotonic() - t0))
        self.assertEqual(rc, 0)
        integrity(self, d.db)
        d.start()
        fa = d.wait_final(a["id"], timeout=60)
        self.assertEqual(fa["status"], "done", "a job accepted before SIGTERM was lost: %r" % fa)
        self.assertEqual(d.stop(), 0)

    def test_results_persist_clean_restart(self):
        d = harness.Daemon(self, workers=2).start()
        _, _, a = d.submit(harness.SPEC)
        self.assertEqual(d.wait_final(a["id"], 60)["status"], "done")
        st, hdr, body = d.request("GET", "/v1/jobs/%s/result" % a["id"])
        self.assertEqual(st, 200)
        etag = hdr.get("etag")
        st, _, listed = d.json("GET", "/v1/jobs")
        self.assertEqual(d.stop(), 0, "SIGTERM did not exit 0")
        integrity(self, d.db)
        d.start()
        self.assertEqual(d.request("GET", "/healthz")[0], 200)
        doc = d.status(a["id"])
        self.assertEqual(doc["status"], "done")
        st2, hdr2, body2 = d.request("GET", "/v1/jobs/%s/result" % a["id"])
        self.assertEqual(st2, 200)
        self.assertEqual(body2, body, "the result changed across a restart")
        self.assertEqual(hdr2.get("etag"), etag)
        st3, _, _ = d.request("GET", "/v1/jobs/%s/result" % a["id"],
                              headers={"If-None-Match": etag})
        self.assertEqual(st3, 304)
        st4, _, doc4 = d.submit(harness.SPEC)
        self.assertEqual(st4, 200)
        self.assertTrue(doc4["cached"])
        self.assertEqual(doc4["id"], a["id"])
        st5, _, listed2 = d.json("GET", "/v1/jobs")
        self.assertEqual([j["id"] for j in listed2["jobs"]], [j["id"] for j in listed["jobs"]])
        self.assertEqual(d.stop(), 0)
        integrity(self, d.db)

    def test_crash_loop_ends_failed(self):
        # a job whose runs keep crashing the daemon (a fatal signal while it runs) must end
        # failed, not loop forever
        d = harness.Daemon(self, workers=1).start()
        _, _, a = d.submit(harness.long_spec(5000.0))
        kills = 0
        while True:
            doc = d.wait_running(a["id"], timeout=10)
            if doc["status"] != "running":
                break
            self.assertLessEqual(kills, 5, "still re-running after %d crashes" % kills)
            d.proc.send_signal(signal.SIGSEGV)
            d.proc.wait(10)
            self.assertEqual(d.proc.returncode, -signal.SIGSEGV, "the signal's own end")
            d.kill9()                     # reap, keep the harness's bookkeeping
            kills += 1
            d.start()
        print("\n  crash loop: %d crashes, then %s" % (kills, doc["status"]))
        self.assertEqual(doc["status"], "failed", doc)
        self.assertIsInstance(doc["error"], dict)
        self.assertIn("crashed the worker 3 times", doc["error"]["detail"])
        self.assertEqual(kills, 3)
        # the daemon goes on serving
        _, _, b = d.submit(SHORT)
        self.assertEqual(d.wait_final(b["id"], 30)["status"], "done")
        self.assertEqual(d.stop(), 0)
        integrity(self, d.db)

    def test_outside_kills_do_not_fail_a_good_job(self):
        # kill -9 of the daemon around a job that is merely running (an operator's restart)
        # is not the job's fault: after 4 such restarts it still runs to the end
        d = harness.Daemon(self, workers=1).start()
        spec = harness.long_spec(800.0)
        _, _, a = d.submit(spec)
        for k in range(4):
            doc = d.wait_running(a["id"], timeout=10)
            self.assertEqual(doc["status"], "running", "restart %d: %r" % (k, doc))
            d.kill9()
            d.start()
        doc = d.wait_final(a["id"], 120)
        self.assertEqual(doc["status"], "done", doc)
        self.assertEqual(d.stop(), 0)
        integrity(self, d.db)

    def test_unusable_db_fails_fast(self):
        d = harness.Daemon(self, workers=1,
                           db="/nonexistent-gimbal-dir/sub/gimbal.db")
        with self.assertRaises(AssertionError):
            d.start(timeout=10)
        self.assertIsNotNone(d.proc.returncode)
        self.assertNotEqual(d.proc.returncode, 0)
        self.assertNotEqual(d.proc.returncode, -9, "had to be killed: it hung")
        self.assertTrue(d.stderr_text().strip(), "no message on stderr")

    def test_sigterm_idle_exit_0(self):
        d = harness.Daemon(self, workers=2).start()
        t0 = time.monotonic()
        self.assertEqual(d.stop(timeout=10), 0)
        print("\n  idle SIGTERM: %.3f s" % (time.monotonic() - t0))
        # SIGINT too (Ctrl-C in a terminal)
        d.start()
        d.proc.send_signal(signal.SIGINT)
        self.assertEqual(d.proc.wait(10), 0)
        d.kill9()
        integrity(self, d.db)


# An ihb continuation of ~1.5 s of CPU (1797 flows): R+ over [2.86, 3.08] up to 4T.
CONT = {"kind": "ihb", "method": "shooting", "model": {"gamma": 2.95},
        "initial": [-2, -3, -3], "max_points": 4,
        "continuation": {"parameter": "gamma", "from": 2.86, "to": 3.08,
                         "max_points": 200, "max_period": 4}}

_TIMES = re.compile(rb'"[a-z_]*_s":[-+0-9.eE]+')


def no_times(body):
    """The result bytes with every time of the cost block (wall_s, continuation_s, ...) 0."""
    return _TIMES.sub(b'"t_s":0', body)


def checkpoint_rows(db, job):
    con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
    try:
        return con.execute("SELECT count(*) FROM checkpoints WHERE job=?", (job,)).fetchone()[0]
    except sqlite3.OperationalError:     # the table not made yet
        return 0
    finally:
        con.close()


# The same on the IHB equations at N = 96 (~1 s of CPU, half of it the continuation): the
# period doubling of R- near 3.084.
CONT_IHB = {"kind": "ihb", "model": {"gamma": 3.08}, "q": 1, "harmonics": 96,
            "initial": [-0.025557110792, -0.205927904987, -0.143875517766], "max_points": 2,
            "continuation": {"from": 3.078, "to": 3.09, "on": "ihb"}}

# A simulate run of ~0.7 s of CPU in the error-targeted mode (taylor, its companion and
# the dop853 check run over 1200 T) with a spectrum.
LONG_SIM = {"kind": "simulate", "model": {"gamma": 2.7}, "t_end": {"periods": 1200},
            "integrator": {"error": 1e-8}, "output": {"spectrum": {"samples": 16384}}}


class Checkpoints(unittest.TestCase):
    def kill9_resumes(self, spec, what, pattern):
        # The kill follows the first checkpoint row seen in the store (polled every 10 ms),
        # not a time: a checkpoint is kept after 100 ms of the run, when (wall >= CPU) at
        # most 0.1 s of its >= 0.7 s of CPU are done, however fast or slow the machine.
        d = harness.Daemon(self, workers=1, extra=["--checkpoint-ms", "100"]).start()
        _, _, doc = d.submit(spec)
        job = doc["id"]
        deadline = time.monotonic() + 300
        while checkpoint_rows(d.db, job) < 1:
            self.assertLess(time.monotonic(), deadline, "no checkpoint within 300 s")
            self.assertNotEqual(d.status(job)["status"], "done", "done before a checkpoint")
            time.sleep(0.01)
        d.kill9()
        d.start()
        final = d.wait_final(job, 300)
        self.assertEqual(final["status"], "done", final)
        log = d.stderr_text()
        m = re.search(pattern, log)
        self.assertIsNotNone(m, "the restart went on from the checkpoint:\n" + log[-2000:])
        self.assertGreater(int(m.group(1)), 0)
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % job)
        self.assertEqual(st, 200)
        path = os.path.join(d.tmpdir, "spec.json")
        with open(path, "w") as f:
            json.dump(spec, f)
        p = harness.run_cli(["run", path, "--no-cache", "--progress", "none"], timeout=300)
        self.assertEqual(p.returncode, 0, p.stderr[-500:])
        self.assertEqual(no_times(body), no_times(p.stdout),
                         "the %s resumed from its checkpoint differs from gimbal run" % what)
        self.assertEqual(d.stop(), 0)
        self.assertEqual(checkpoint_rows(d.db, job), 0, "the checkpoint goes once done")
        integrity(self, d.db)
        print("\n  %s, kill -9 after the first checkpoint: %s" % (what, m.group(0)))

    def test_kill9_resumes_continuation(self):
        self.kill9_resumes(CONT, "ihb continuation",
                           r"resumed from a checkpoint: \d+ points and (\d+) flows")


    def test_kill9_resumes_continuation_on_ihb(self):
        self.kill9_resumes(CONT_IHB, "ihb continuation on the ihb equations",
                           r"resumed from a checkpoint: \d+ steps and (\d+) monodromies")

    def test_kill9_resumes_simulate(self):
        self.kill9_resumes(LONG_SIM, "simulate run",
                           r"resumed from a checkpoint: \d+ integrations \((\d+) RHS")


class StoreFull(unittest.TestCase):
    def test_full_store_fails_the_job_and_the_daemon_goes_on(self):
        # A 1 MiB cap: the 1.66 MB result below cannot fit, the 167 KB one can.
        cap = 1 << 20
        d = harness.Daemon(self, workers=1, extra=["--store-max-bytes", str(cap)]).start()
        big = {"kind": "simulate", "t_end": 5000.0, "output": {"max_points": 20000}}
        _, _, a = d.submit(big)
        fa = d.wait_final(a["id"], timeout=60)
        self.assertEqual(fa["status"], "failed", fa)
        err = fa.get("error") or {}
        self.assertEqual(err.get("status"), 507, fa)
        self.assertTrue(err.get("type", "").endswith("/store-full"), fa)
        self.assertIn("store-max-bytes", err.get("detail", ""))
        st, _, _ = d.json("GET", "/v1/jobs/%s/result" % a["id"])
        self.assertNotEqual(st, 200)
        # the daemon goes on: health, and a job that fits runs to done
        st, _, _ = d.json("GET", "/healthz")
        self.assertEqual(st, 200)
        _, _, b = d.submit(SHORT)
        fb = d.wait_final(b["id"], timeout=60)
        self.assertEqual(fb["status"], "done", fb)
        st, _, r = d.json("GET", "/v1/jobs/%s/result" % b["id"])
        self.assertEqual((st, r["kind"]), (200, "simulate"))
        self.assertEqual(d.stop(), 0)
        integrity(self, d.db)
        # after a restart the failed job stays failed (not rerun), the done one is served
        d.start()
        self.assertEqual(d.status(a["id"])["status"], "failed")
        st, _, r2 = d.json("GET", "/v1/jobs/%s/result" % b["id"])
        self.assertEqual((st, r2), (200, r))
        self.assertEqual(d.stop(), 0)
        integrity(self, d.db)
        print("\n  store capped at %d bytes: the big job failed 507 store-full, the small "
              "one done; store file %d bytes" % (cap, os.path.getsize(d.db)))


if __name__ == "__main__":
    harness.main()
