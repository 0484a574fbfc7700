#!/usr/bin/env python3
"""
test_tasks.py: one job's tasks spread over every worker (server/tasks.h), with a real
multi-task job: a bifurcation sweep in mode "fixed", where every group of 8 consecutive
parameter values is a task (the default dop853 runs them through the batched stepper;
another method, as FAILING's rk4, makes every value a task).

- speed-up: the same sweep on daemons with --workers 1 and 2, both times printed (not
  asserted: timings belong to benchmarks); asserted is that the two workers run tasks of
  one job at the same time (gimbal_tasks_running reaches 2);
- same bytes: the daemon's result (2 workers) equals `gimbal run --workers 1` and
  `gimbal run --workers 2` byte for byte, except cost.wall_s, the one number that
  differs between two runs of any job (a sum of the tasks' wall times);
- /metrics counts the tasks (gimbal_tasks_completed_total, gimbal_tasks_running);
- progress is (tasks done + running fractions) / n: it rises without going back;
- DELETE mid-sweep: the job ends cancelled quickly (latency printed) and the workers are
  free again;
- a failing task (one value whose integration blows up) fails the job with that task's
  problem, in the daemon and in `gimbal run`;
- SIGTERM mid-sweep puts the job back to queued; kill -9 mid-sweep leaves it to be
  re-queued by recovery; after each restart it ends done with the same bytes;
- finished tasks survive a kill -9 (the sweep, and a control scan of scalar rows): each
  task that took 0.2 s or more is recorded in the store (its output bytes and their SHA-256), the restarted attempt takes the recorded
  ones instead of running them (the log says how many), the result is the same bytes,
  and the records are gone once the job is done; a sweep's restored values are listed at
  /partial while the rest runs, equal to the result's;
  and a basin job on a 3-D grid (micm: its node images in 3 slabs, the job's units, each recorded as it finishes): killed once a
  slab is recorded, the restarted attempt takes the recorded slabs (the log says how
  many) and the result is `gimbal run`'s bytes (the cost block aside); and a 20^3 basin
  job killed in its settling on 2 workers (once a settle task row is written: a round's
  tasks are committed together), restarted on 1: the restart loads every recorded settle
  task as its round begins (the log names each round and how many of its tasks), runs
  the rest, and gives `gimbal run`'s bytes and cost counts (its wall times aside).

    python3 tests/integration/test_tasks.py --gimbal build/it/gimbal
"""

import datetime
import json
import os
import re
import shutil
import sqlite3
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

# The sweep of the task statement: 40 values, each a task of 28 forcing periods.
SWEEP = {"kind": "bifurcation", "parameter": "gamma", "from": 2.5, "to": 3.1, "count": 40,
         "transient_periods": 20, "sample_periods": 8, "mode": "fixed"}


def heavy(count=40, transient=200):
    """The same sweep with longer tasks (about 1.5 s of work on one core for 40 values with
    the scalar stepper, about a quarter of that batched),
    so that the timing is not lost in polling and start-up noise."""
    s = dict(SWEEP)
    s.update(count=count, transient_periods=transient, sample_periods=64)
    return s


# One value (the third) blows up under a coarse fixed step: gamma = 9e5 with RK4, h = 0.5.
FAILING = {"kind": "bifurcation", "parameter": "gamma",
           "values": [2.5, 2.6, 900000, 2.7, 2.8, 2.9, 3.0, 3.1] * 3,
           "transient_periods": 100, "sample_periods": 8, "mode": "fixed",
           "integrator": {"method": "rk4", "h": 0.5}}

_WALL = re.compile(rb'"wall_s":[^,}]*')


def no_wall(body):
    """The result bytes with cost.wall_s (and any other wall_s) set to 0."""
    return _WALL.sub(b'"wall_s":0', body)


def seconds(doc):
    """finished_at - started_at of a status document, in seconds (ms resolution)."""
    def t(s):
        return datetime.datetime.strptime(s, "%Y-%m-%dT%H:%M:%S.%fZ")
    return (t(doc["finished_at"]) - t(doc["started_at"])).total_seconds()


class Tasks(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="gimbal-tasks-")
        self.addCleanup(shutil.rmtree, self.tmp, True)

    def daemon(self, workers, db=None):
        d = harness.Daemon(self, workers=workers, db=db).start()
        st, _, doc = d.json("POST", "/v1/jobs", SWEEP)
        if st == 422 and doc and doc.get("type", "").endswith("/unknown-kind"):
            self.skipTest("this build has no bifurcation kind yet: %s" % doc.get("detail"))
        self.assertIn(st, (200, 202), doc)
        self.assertEqual(d.wait_final(doc["id"], 60)["status"], "done")
        return d

    def spec_file(self, spec, name="spec.json"):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            json.dump(spec, f)
        return path

    def run_cli(self, spec, workers):
        p = harness.run_cli(["run", self.spec_file(spec), "--no-cache",
                             "--workers", str(workers)], timeout=120)
        self.assertEqual(p.returncode, 0, "gimbal run --workers %d: rc %d, stderr %r"
                         % (workers, p.returncode, p.stderr[-500:]))
        return p.stdout

    def timed(self, d, spec):
        """Submit spec, wait for done; (seconds of running, result bytes)."""
        _, _, doc = d.submit(spec)
        final = d.wait_final(doc["id"], 120)
        self.assertEqual(final["status"], "done", final)
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % doc["id"])
        self.assertEqual(st, 200)
        return seconds(final), body

    def test_two_workers_faster_same_bytes(self):
        d1 = self.daemon(1)
        d2 = self.daemon(2)
        m0 = harness.parse_prometheus(d2.request("GET", "/metrics")[2].decode())
        ratio, tries = None, []
        for attempt in range(2):
            # a new count each try: a new id, so neither daemon answers from its cache
            spec = heavy(count=40 + attempt)
            t1, b1 = self.timed(d1, spec)
            t2, b2 = self.timed(d2, spec)
            self.assertEqual(no_wall(b1), no_wall(b2),
                             "1 and 2 workers give different result bytes")
            tries.append((t1, t2))
            print("\n  %d-value sweep: %.3f s with --workers 1, %.3f s with --workers 2 "
                  "(ratio %.2f)" % (spec["count"], t1, t2, t2 / t1))
            ratio = t2 / t1
            if ratio < 0.75:
                break
        m1 = harness.parse_prometheus(d2.request("GET", "/metrics")[2].decode())
        self.assertEqual(m1["types"].get("gimbal_tasks_running"), "gauge")
        self.assertEqual(m1["types"].get("gimbal_tasks_completed_total"), "counter")
        done = (harness.metric(m1, "gimbal_tasks_completed_total")
                - harness.metric(m0, "gimbal_tasks_completed_total"))
        self.assertEqual(done, sum((40 + i + 7) // 8 for i in range(len(tries))),
                         "gimbal_tasks_completed_total counts every task of the sweeps "
                         "(a group of 8 values each)")
        self.assertEqual(harness.metric(m1, "gimbal_tasks_running"), 0)
        # the daemon's bytes are gimbal run's, with 1 and with 2 threads
        r1 = self.run_cli(spec, 1)
        r2 = self.run_cli(spec, 2)
        self.assertEqual(no_wall(r1), no_wall(r2), "gimbal run: --workers 1 and 2 differ")
        self.assertEqual(no_wall(b2), no_wall(r1), "daemon result differs from gimbal run")
        self.assertEqual(len(json.loads(r1)["values"]), spec["count"])
        # Timings are printed, never asserted (they belong to benchmarks, and ctest -j
        # runs other tests beside this one). What is asserted is the state that makes the
        # speed-up possible: both workers run tasks of one job at the same time.
        _, _, doc = d2.submit(heavy(count=60))
        peak = 0
        while True:
            m = harness.parse_prometheus(d2.request("GET", "/metrics")[2].decode())
            peak = max(peak, harness.metric(m, "gimbal_tasks_running"))
            st = d2.status(doc["id"])
            if st["status"] not in ("queued", "running"):
                break
        self.assertEqual(st["status"], "done")
        print("  most tasks of one job running at once on 2 workers: %d" % peak)
        self.assertEqual(peak, 2, "the two workers never ran tasks of one job together")

    def test_progress_then_cancel_mid_sweep(self):
        d = self.daemon(2)
        _, _, doc = d.submit(heavy(count=300))
        job = doc["id"]
        seen = [0.0]

        def rising(s):
            p = s["progress"]
            self.assertGreaterEqual(p, seen[-1] - 1e-12, "progress went back: %r" % seen)
            seen.append(p)
            return s["status"] == "running" and p >= 0.05
        d.wait_until(job, rising, 60, "progress >= 0.05")
        self.assertLess(seen[-1], 0.5)
        t0 = time.monotonic()
        st, _, body = d.request("DELETE", "/v1/jobs/" + job)
        self.assertIn(st, (200, 202), body)
        final = d.wait_final(job, 10)
        latency = time.monotonic() - t0
        print("\n  cancel mid-sweep at progress %.3f: cancelled %.1f ms after DELETE"
              % (seen[-1], 1e3 * latency))
        self.assertEqual(final["status"], "cancelled", final)
        self.assertLess(latency, 1.0)
        self.assertLess(final["progress"], 1)
        st, hdr, body = d.request("GET", "/v1/jobs/%s/result" % job)
        harness.check_problem(self, st, hdr, body, 409, what="result of a cancelled sweep")
        # no task of it keeps running, and both workers take new work
        m = harness.parse_prometheus(d.request("GET", "/metrics")[2].decode())
        self.assertEqual(harness.metric(m, "gimbal_tasks_running"), 0)
        _, _, a = d.submit({"kind": "simulate", "t_end": 60.0})
        _, _, b = d.submit(heavy(count=4, transient=20))
        self.assertEqual(d.wait_final(a["id"], 30)["status"], "done")
        self.assertEqual(d.wait_final(b["id"], 30)["status"], "done")

    def test_failing_task_fails_job(self):
        d = self.daemon(2)
        _, _, doc = d.submit(FAILING)
        final = d.wait_final(doc["id"], 60)
        self.assertEqual(final["status"], "failed", final)
        err = final["error"]
        self.assertIsInstance(err, dict, final)
        for k in ("type", "title", "status", "detail"):
            self.assertIn(k, err)
        self.assertIn("non-finite", err["detail"], err)
        st, hdr, body = d.request("GET", "/v1/jobs/%s/result" % doc["id"])
        harness.check_problem(self, st, hdr, body, 409, what="result of a failed sweep")
        m = harness.parse_prometheus(d.request("GET", "/metrics")[2].decode())
        self.assertEqual(harness.metric(m, "gimbal_tasks_running"), 0)
        # gimbal run fails the same way, on any number of threads
        for w in (1, 2):
            p = harness.run_cli(["run", self.spec_file(FAILING), "--no-cache",
                                 "--workers", str(w)], timeout=60)
            self.assertEqual(p.returncode, 1, p.stderr[-500:])
            self.assertEqual(p.stdout, b"")
            # the problem document is stderr's last line (progress lines may come first)
            self.assertIn("non-finite", json.loads(p.stderr.strip().splitlines()[-1])["detail"])

    def test_sigterm_and_kill9_mid_sweep(self):
        db = os.path.join(self.tmp, "restart.db")
        d = self.daemon(2, db=db)
        spec = heavy(count=120)
        _, _, doc = d.submit(spec)
        job = doc["id"]
        d.wait_until(job, lambda s: s["progress"] >= 0.05, 60, "progress >= 0.05")
        self.assertEqual(d.stop(), 0, "SIGTERM mid-sweep: exit 0")
        d.start()
        doc = d.status(job)
        self.assertIn(doc["status"], ("queued", "running"), doc)
        d.wait_until(job, lambda s: s["status"] == "running" and s["progress"] >= 0.05, 60,
                     "running again")
        d.kill9()
        d.start()
        final = d.wait_final(job, 120)
        self.assertEqual(final["status"], "done", final)
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % job)
        self.assertEqual(st, 200)
        self.assertEqual(no_wall(body), no_wall(self.run_cli(spec, 2)),
                         "the sweep run again after restarts differs from gimbal run")
        self.assertEqual(d.stop(), 0)

    def test_kill9_keeps_finished_tasks(self):
        # 4 tasks (groups of 8 values) of 6064 periods each: ~0.75 s of CPU per task with
        # the batched stepper (at 1564 periods a task took ~0.2 s, the daemon's threshold
        # for recording one, GB_RECORD_MIN_S: no row was written and the wait hung)
        self.kill9_keeps_finished_tasks(heavy(count=32, transient=6000), "sweep", group=8)

    def test_kill9_keeps_finished_control_tasks(self):
        # a control scan of scalar rows: the uncontrolled run and 3 values, 1505
        # periods each (~0.35 s of CPU per task)
        spec = {"kind": "control", "model": {"gamma": 2.822},
                "initial": [0.12065719425, 0.371906306461, 0.284287959965],
                "strategy": {"type": "constant_torque", "t_on_periods": 5},
                "periods": 1500, "transient_periods": 400, "exponent": False,
                "scan": {"parameter": "value", "from": 0, "to": 0.04, "count": 3}}
        self.kill9_keeps_finished_tasks(spec, "control scan")

    def kill9_keeps_finished_tasks(self, spec, what, group=0):
        db = os.path.join(self.tmp, "records.db")
        d = self.daemon(1, db=db)
        # The kill follows the first task row seen in the store (polled every 10 ms),
        # not a progress figure or a time: with one worker at least 3 of the 4 tasks
        # (>= 1 s of CPU on any machine) are then still to run, however fast or slow it is.
        _, _, doc = d.submit(spec)
        job = doc["id"]
        deadline = time.monotonic() + 600
        recorded = 0
        while recorded < 1:
            self.assertLess(time.monotonic(), deadline, "no task recorded within 600 s")
            self.assertNotIn(d.status(job)["status"], harness.FINAL,
                             "the job ended before a task was recorded (tasks shorter "
                             "than the daemon's GB_RECORD_MIN_S are not)")
            con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
            try:
                recorded = con.execute("SELECT count(*) FROM tasks WHERE job=?",
                                       (job,)).fetchone()[0]
            except sqlite3.OperationalError:  # the table not made yet
                recorded = 0
            finally:
                con.close()
            if recorded < 1:
                time.sleep(0.01)
        d.kill9()
        con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
        try:
            restored = [r[0] for r in con.execute("SELECT task FROM tasks WHERE job=?", (job,))]
        finally:
            con.close()
        d.start()
        # the restored tasks' values are listed at /partial while the rest runs (a sweep:
        # group values a task), once each
        items, nxt = [], 0
        while group:
            st, _, doc = d.json("GET", "/v1/jobs/%s/partial?from=%d" % (job, nxt))
            self.assertEqual(st, 200, doc)
            if doc["status"] != "running":
                if doc["status"] in harness.FINAL:
                    break
                time.sleep(0.01)
                continue
            items += doc["items"]
            nxt = doc["next"]
            if {i["index"] for i in items} >= {t * group + k for t in restored
                                               for k in range(group)}:
                break
            time.sleep(0.01)
        final = d.wait_final(job, 600)
        self.assertEqual(final["status"], "done", final)
        log = d.stderr_text()
        m = re.search(r"(\d+) of its 4 tasks were recorded by an earlier attempt", log)
        self.assertIsNotNone(m, "the restart took the recorded tasks:\n" + log[-2000:])
        self.assertGreaterEqual(int(m.group(1)), recorded)
        self.assertLess(int(m.group(1)), 4)
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % job)
        self.assertEqual(st, 200)
        self.assertEqual(no_wall(body), no_wall(self.run_cli(spec, 1)),
                         "the %s finished from its records differs from gimbal run" % what)
        if group:
            res = json.loads(body)
            idx = [i["index"] for i in items]
            self.assertEqual(len(idx), len(set(idx)), "a value listed twice: %r" % idx)
            want = {t * group + k for t in restored for k in range(group)}
            self.assertTrue(want <= set(idx), "restored values %r not all listed while "
                            "running: %r" % (sorted(want), sorted(idx)))
            for it in items:
                k = it["index"]
                self.assertEqual((it["value"], it["points"], it["period"], it["winding"]),
                                 (res["values"][k], res["points"][k], res["period"][k],
                                  res["winding"][k]), "listed value %d" % k)
        self.assertEqual(d.stop(), 0)
        con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
        try:
            left = con.execute("SELECT count(*) FROM tasks").fetchone()[0]
        finally:
            con.close()
        self.assertEqual(left, 0, "the records go once the job is done")
        print("\n  %s, kill -9 after the first task row: %s of 4 tasks taken from the "
              "records, same bytes as gimbal run" % (what, m.group(1)))

    def test_kill9_keeps_finished_basin_slabs(self):
        # 2184 cells: node images in 3 slabs of at most 1024 cells (about 50 ms each on a
        # core), then the map and the settling (about 0.5 s): the kill follows the first
        # slab row, so the job is still running then
        spec = {"kind": "basin", "model": {"gamma": 2.9}, "check_cells": 30,
                "grid": {"x1": {"from": -2, "to": 2, "count": 12},
                         "beta": {"from": -3.141592653589793, "to": 3.141592653589793,
                                  "count": 13},
                         "beta_dot": {"from": -3, "to": 3, "count": 14}}}
        db = os.path.join(self.tmp, "slabs.db")
        d = self.daemon(1, db=db)
        _, _, doc = d.submit(spec)
        job = doc["id"]
        deadline = time.monotonic() + 600
        recorded = 0
        while recorded < 1:
            self.assertLess(time.monotonic(), deadline, "no slab recorded within 600 s")
            con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
            try:
                recorded = con.execute("SELECT count(*) FROM tasks WHERE job=?",
                                       (job,)).fetchone()[0]
            except sqlite3.OperationalError:  # the table not made yet
                recorded = 0
            finally:
                con.close()
            if recorded < 1:
                time.sleep(0.01)
        d.kill9()
        d.start()
        final = d.wait_final(job, 600)
        self.assertEqual(final["status"], "done", final)
        log = d.stderr_text()
        m = re.search(r"(\d+) of its 3 units were recorded by an earlier attempt", log)
        self.assertIsNotNone(m, "the restart took the recorded slabs:\n" + log[-2000:])
        self.assertGreaterEqual(int(m.group(1)), recorded)
        self.assertLessEqual(int(m.group(1)), 3)
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % job)
        self.assertEqual(st, 200)
        self.assertEqual(cut_cost(body), cut_cost(self.run_cli(spec, 1)),
                         "the basin job finished from its slabs differs from gimbal run")
        self.assertEqual(d.stop(), 0)
        con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
        try:
            left = con.execute("SELECT count(*) FROM tasks").fetchone()[0]
        finally:
            con.close()
        self.assertEqual(left, 0, "the records go once the job is done")
        print("\n  basin job, kill -9 after the first slab row: %s of 3 slabs taken from "
              "the records, same bytes as gimbal run" % m.group(1))

    def test_kill9_keeps_basin_settle_rounds(self):
        # 8000 cells: node images in 8 slabs (the units, keys 0..7), then 7 settling
        # rounds of 512-cell tasks (recorded under keys 8 + (round << 20) + task, as
        # `gimbal run --mpi` records them), about 0.5 s of CPU in all. The kill follows
        # the first settle task row (round 1's, written once round 2 runs), on 2 workers;
        # the restart runs on 1, so the rounds' tasks made on 2 threads meet 1 thread's.
        spec = {"kind": "basin", "model": {"gamma": 2.9}, "check_cells": 30,
                "grid": {"x1": {"from": -2, "to": 2, "count": 20},
                         "beta": {"from": -3.141592653589793, "to": 3.141592653589793,
                                  "count": 20},
                         "beta_dot": {"from": -3, "to": 3, "count": 20}}}
        units = 8
        db = os.path.join(self.tmp, "rounds.db")
        d = harness.Daemon(self, workers=2, db=db).start()
        _, _, doc = d.submit(spec)
        job = doc["id"]
        deadline = time.monotonic() + 600
        while True:
            self.assertLess(time.monotonic(), deadline, "no settle task recorded in 600 s")
            con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
            try:
                n = con.execute("SELECT count(*) FROM tasks WHERE job=? AND task>=?",
                                (job, units)).fetchone()[0]
            except sqlite3.OperationalError:  # the table not made yet
                n = 0
            finally:
                con.close()
            if n > 0:
                break
            time.sleep(0.01)
        d.kill9()
        con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
        try:
            rows = [r[0] for r in con.execute("SELECT task FROM tasks WHERE job=? AND "
                                              "task>=?", (job, units))]
        finally:
            con.close()
        rounds = sorted({(k - units) >> 20 for k in rows})
        d.workers = 1
        d.start()
        final = d.wait_final(job, 600)
        self.assertEqual(final["status"], "done", final)
        log = d.stderr_text()
        m = re.search(r"(\d+) settle tasks of its rounds were recorded by an earlier "
                      r"attempt", log)
        self.assertIsNotNone(m, "the restart took the recorded settle tasks:\n" + log[-2000:])
        self.assertEqual(int(m.group(1)), len(rows), "every row (its hash holds) is taken")
        taken = [(int(r), int(g), int(t)) for r, g, t in re.findall(
            r"settling round (\d+): (\d+) of its (\d+) tasks were recorded by an earlier "
            r"attempt: not run again", log)]
        self.assertEqual([r - 1 for r, _, _ in taken], rounds,
                         "each recorded round is loaded as it begins:\n" + log[-2000:])
        self.assertEqual(sum(g for _, g, _ in taken), len(rows),
                         "every recorded task is loaded, none run again")
        self.assertTrue(all(g == t for _, g, t in taken[:-1]),
                        "the rounds before the last recorded one are whole: %r" % taken)
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % job)
        self.assertEqual(st, 200)
        res = json.loads(body)
        self.assertGreater(res["cost"]["settle_rounds"], rounds[-1] + 1,
                           "killed in its settling, not after it")
        ref = self.run_cli(spec, 1)
        self.assertEqual(cut_cost(body), cut_cost(ref),
                         "the basin job finished from its rounds differs from gimbal run")
        # and so do the cost block's counts (rounds, integrations, periods, how the cells
        # were decided): the loaded tasks bring their tallies (all but the wall times)
        counts = lambda c: {k: v for k, v in c.items()
                            if "wall" not in k and "per_second" not in k}
        self.assertEqual(counts(res["cost"]), counts(json.loads(ref)["cost"]))
        self.assertEqual(d.stop(), 0)
        con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
        try:
            left = con.execute("SELECT count(*) FROM tasks").fetchone()[0]
        finally:
            con.close()
        self.assertEqual(left, 0, "the records go once the job is done")
        print("\n  basin job, kill -9 in its settling (2 workers): %d settle tasks of rounds "
              "%s taken from the records (%s) by the restart on 1 worker, of %d rounds; "
              "same bytes as gimbal run" % (len(rows), [r + 1 for r in rounds],
                                            ", ".join("%d/%d" % (g, t) for _, g, t in taken),
                                            res["cost"]["settle_rounds"]))


def cut_cost(b):
    """The result bytes without their ,"cost":{...} member (its wall times)."""
    i = b.find(b',"cost":{')
    if i < 0:
        return b
    depth = 0
    for j in range(i + 8, len(b)):
        depth += (b[j:j + 1] == b"{") - (b[j:j + 1] == b"}")
        if depth == 0:
            return b[:i] + b[j + 1:]
    raise AssertionError("unbalanced cost block")


if __name__ == "__main__":
    harness.main()
