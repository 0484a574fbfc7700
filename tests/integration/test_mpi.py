#!/usr/bin/env python3
"""
test_mpi.py: `mpirun -np N gimbal run --mpi` gives the bytes of the one-process run.

Reference: `gimbal run --no-cache SPEC` (one process, its threads). Compared: the result
bytes with the cost block cut (its wall times are the units' own), exactly.

- a fixed-mode bifurcation (5 units), a Lyapunov sweep (3 units), a basin job (one
  unit) and two control scans (batched rows: 3 units; scalar rows: 5) at np 1, 2 and 3 (--oversubscribe): the one-process bytes; the result lands in
  the store as a done job (the stored bytes are the printed ones, `gimbal run --db` on that
  store prints them from the cache) and the unit rows are gone;
- a basin job on a 3-D grid (micm: 3 slabs of node images as units, then every rank maps
  its copy and the settling round's 5 tasks go over the ranks, api.h gb_job_stage_*) at
  np 2 and 3 likewise (np 1 below), and at np 1 and 2 with 2 compute threads a rank
  (--threads 2): at np 1 both threads ran slabs and settle tasks (rank 0's count on
  stderr: the 3 slabs and the 11 tasks on 2 of the 2 threads);
- a lost rank midway (rank 1 killed with SIGKILL once 2 of 8 units are recorded; a
  Lyapunov sweep, and a control scan of scalar rows): mpirun
  ends the run, rank 0 says how many units are recorded and writes the job's row as
  failed (problem job-failed 500 with its instance, the progress reached); the same
  command at np 2 loads them (stderr says so), runs only the rest, prints the
  one-process bytes and the row is done; the same for the basin job at np 2 (killed
  once 1 of its 3 slabs is recorded; when rank 1 was already idle, rank 0 may finish:
  then its result is the one-process bytes), and killed in its settling (once the slabs
  and a settle task are recorded: the row, read through a daemon on the store, failed,
  in settling round 1, or lost in the reduce, whose handler writes nothing), then run
  again at np 2 (with all its slabs recorded, it is in its reduce at once): while it
  runs, the daemon shows the job running with owner "mpi pid P on HOST" (rank 0's pid)
  and a heartbeat, a POST of the same spec answers 202 running and queues nothing (the
  daemon's worker stays idle: the row keeps its owner), and DELETE is 409; then rank 0
  is killed with SIGKILL (no handler runs) and the daemon shows the job failed, "lost:
  its process is gone", naming that owner; then np 1 goes on from the recorded slabs
  and settle tasks: the one-process bytes, the row done;
- a basin job (20^3, 7 settling rounds) posted to a daemon killed with SIGKILL in its
  settling (once a settle task row is written): `gimbal run --mpi` at np 2 on the
  daemon's store takes its slabs and every settle task it recorded (the same keys and
  bytes), and prints the one-process bytes;
- a failing unit (rk4 with h = 1.5 diverges at gamma 3): exit 1, the problem of that
  unit on stderr as the one-process run reports it; the units that finished are
  recorded; the job's row is failed with that problem (and its instance), which a
  daemon on the store then serves.
- `gimbal serve --launcher 'mpirun ... -np 3' --launch-min-units 4`: a posted job of 8
  units runs through the launcher as an ordinary job (running with 0 < progress < 1 from
  the recorded units, then done), the values of its recorded units are listed at /partial
  while it runs (each once, equal to the result's), and its result is the one-process
  run's bytes (cost aside); a job of 3 units runs on the workers; DELETE of a launched job ends it
  cancelled within 5 s and kills the launched run (its ranks are gone).

Root-safe (OMPI_ALLOW_RUN_AS_ROOT, OMPI_ALLOW_RUN_AS_ROOT_CONFIRM) with inherited
OMPI_*, PMIX_* and PMI_* variables stripped. Exits 77 (ctest: skipped) with a message
only when this gimbal was built without MPI; mpirun missing in a build with MPI fails.

    python3 tests/integration/test_mpi.py --gimbal build/release/gimbal
"""

import json
import os
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

BIF = {"kind": "bifurcation", "parameter": "gamma", "from": 2.6, "to": 3.0, "count": 40,
       "mode": "fixed", "initial": [1, 3, 0], "transient_periods": 40,
       "sample_periods": 16}
LYA = {"kind": "lyapunov", "model": {"gamma": 2.6}, "periods": 100,
       "sweep": {"parameter": "gamma", "from": 2.6, "to": 2.9, "count": 20,
                 "mode": "fixed"}}
BASIN = {"kind": "basin", "model": {"gamma": 2.9},
         "grid": {"x1": 0, "beta": {"from": -3.141592653589793, "to": 3.141592653589793,
                                    "count": 13},
                  "beta_dot": {"from": -3, "to": 3, "count": 13}},
         "check_cells": 50}
# control scans: batched rows (groups of 8: 1 + 2 units), and scalar rows (no exponent:
# a unit a row, 1 + 4 units)
_O = {"model": {"gamma": 2.822}, "initial": [0.12065719425, 0.371906306461, 0.284287959965]}
CONTROL = dict(_O, kind="control", strategy={"type": "constant_torque", "t_on_periods": 4},
               periods=20, transient_periods=8,
               scan={"parameter": "value", "from": 0, "to": 0.04, "count": 12})
CONTROL_ROWS = dict(_O, kind="control", strategy={"type": "bang_bang", "t_on_periods": 4},
                    periods=12, transient_periods=6, exponent=False,
                    scan={"parameter": "threshold", "from": 0.05, "to": 0.1, "count": 4})
# 8 units of about 0.3 s each (one core): the uncontrolled run and 7 scalar rows
CONTROL_LONG = dict(_O, kind="control", strategy={"type": "constant_torque",
                                                  "t_on_periods": 5},
                    periods=1200, transient_periods=300, exponent=False,
                    scan={"parameter": "value", "from": 0, "to": 0.04, "count": 7})
# micm on a 3-D grid: 2184 cells, node images in 3 slabs (units), the map and the
# settling in rank 0's reduce
BASIN3 = {"kind": "basin", "model": {"gamma": 2.9},
          "grid": {"x1": {"from": -2, "to": 2, "count": 12},
                   "beta": {"from": -3.141592653589793, "to": 3.141592653589793,
                            "count": 13},
                   "beta_dot": {"from": -3, "to": 3, "count": 14}},
          "check_cells": 30}
# its settle tasks: a round of 1 (the corners of the attractors' boxes), then 5 and 5
BASIN3_SETTLE_TASKS = 11
# 8000 cells: 8 slabs, 7 settling rounds (1, 12, 12, 12, 3, 1, 1 tasks)
BASIN20 = {"kind": "basin", "model": {"gamma": 2.9}, "check_cells": 30,
           "grid": {"x1": {"from": -2, "to": 2, "count": 20},
                    "beta": {"from": -3.141592653589793, "to": 3.141592653589793,
                             "count": 20},
                    "beta_dot": {"from": -3, "to": 3, "count": 20}}}
# 8 units of about 0.3 s each (one core)
LONG = {"kind": "lyapunov", "model": {"gamma": 2.6}, "periods": 300,
        "sweep": {"parameter": "gamma", "from": 2.6, "to": 2.9, "count": 64,
                  "mode": "fixed"}}
# units 0 and 1 (gamma <= 2) finish, unit 2 (gamma 3) diverges
FAIL = {"kind": "lyapunov", "model": {"gamma": 1.0}, "periods": 20,
        "integrator": {"method": "rk4", "h": 1.5},
        "sweep": {"mode": "fixed", "parameter": "gamma",
                  "values": [0.5 + 0.1 * i for i in range(16)] + [3.0] * 8}}


def mpi_env():
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("OMPI_", "PMIX_", "PMI_"))}
    env.update({"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
                "OMPI_MCA_btl_vader_single_copy_mechanism": "none",
                "OMPI_MCA_btl": "self,vader",
                # 10 s (Open MPI's default is 1 s) from mpirun's SIGTERM to its SIGKILL, so
                # that rank 0 has the time to write the failed row on a loaded machine
                "OMPI_MCA_odls_base_sigkill_timeout": "10"})
    # Under the sanitizer build: Open MPI keeps allocations to the end and unloads its
    # plugins first, so LeakSanitizer reports them from unknown modules that no
    # suppression can name; leak checks of the units (api) are test_api_units'.
    # Address and undefined-behaviour errors still abort the rank.
    env["ASAN_OPTIONS"] = (env.get("ASAN_OPTIONS", "") + ":detect_leaks=0").lstrip(":")
    return env


def cut_cost(b):
    """The result bytes without their ,"cost":{...} member."""
    i = b.find(b',"cost":{')
    if i < 0:
        return b
    depth = 0
    for j in range(i + 8, len(b)):
        depth += (b[j:j + 1] == b"{") - (b[j:j + 1] == b"}")
        if depth == 0:
            return b[:i] + b[j + 1:]
    raise AssertionError("unbalanced cost block")


def mpirun_cmd(n, args):
    return ["mpirun", "--oversubscribe", "-np", str(n), harness.GIMBAL, "run",
            "--mpi"] + list(args)


class Mpi(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="gimbal-mpi-")
        self.addCleanup(shutil.rmtree, self.tmp, True)

    def write(self, name, doc):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            json.dump(doc, f)
        return path

    _refs = {}

    def reference(self, spec):
        """The one-process result of the spec file (computed once per spec text)."""
        with open(spec, "rb") as f:
            key = f.read()
        if key not in Mpi._refs:
            p = harness.run_cli(["run", "--no-cache", spec], timeout=120)
            self.assertEqual(p.returncode, 0, p.stderr[-500:])
            Mpi._refs[key] = p.stdout
        return Mpi._refs[key]

    def mpirun(self, n, args, timeout=120):
        return subprocess.run(mpirun_cmd(n, args), stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, timeout=timeout, env=mpi_env(),
                              stdin=subprocess.DEVNULL)

    def stored(self, db):
        con = sqlite3.connect(db)
        try:
            jobs = con.execute("SELECT status, result FROM jobs").fetchall()
            tasks = con.execute("SELECT count(*) FROM tasks").fetchone()[0]
        finally:
            con.close()
        return jobs, tasks

    def job_row(self, db):
        con = sqlite3.connect(db)
        try:
            return con.execute("SELECT id, status, error, progress, result FROM jobs"
                               ).fetchall()
        finally:
            con.close()

    def recorded(self, db, below=None):
        """The task rows in the store (below: only those of task index < below, e.g. a
        basin job's slabs, whose settle tasks are keyed after them)."""
        try:
            con = sqlite3.connect(db, timeout=5)
            try:
                if below is not None:
                    return con.execute("SELECT count(*) FROM tasks WHERE task < ?",
                                       (below,)).fetchone()[0]
                return con.execute("SELECT count(*) FROM tasks").fetchone()[0]
            finally:
                con.close()
        except sqlite3.Error:
            return 0

    def kill_rank_1_after(self, spec, db, rows, total, said=True, np=3, ref=None,
                          env=None):
        """Run spec at np ranks, SIGKILL rank 1 once `rows` units are recorded; the
        recorded count, or None when rank 0 finished (its result then is ref's bytes).
        said: rank 0 says where the run stands (in its loop; in a reduce, with rank 1
        idle, rank 0 may finish, or mpirun may SIGKILL it without a SIGTERM first)."""
        proc = subprocess.Popen(mpirun_cmd(np, [spec, "--db", db]), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, env=dict(mpi_env(), **(env or {})),
                                stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            deadline = time.time() + 90
            recorded, victim = 0, None
            # rank 1 first (a scan of /proc), so that the kill follows the count at once
            while victim is None and time.time() < deadline and proc.poll() is None:
                victim = self.rank_pid(proc.pid, 1)
                time.sleep(0.01)
            self.assertIsNotNone(victim, "rank 1 not found")
            while time.time() < deadline and proc.poll() is None:
                recorded = self.recorded(db)
                if recorded >= rows:
                    break
                time.sleep(0.01)
            self.assertGreaterEqual(recorded, rows, "no units recorded")
            self.assertIsNone(proc.poll(), "the run ended before the kill")
            os.kill(victim, signal.SIGKILL)
            out, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        self.assertNotEqual(proc.returncode, 0)
        if ref is not None and out != b"":
            self.assertEqual(cut_cost(out), cut_cost(ref), "the result of rank 0")
            return None
        self.assertEqual(out, b"", "a result from a run that lost a rank")
        if said:
            self.assertIn(b"units recorded in the store; the same command runs the rest",
                          err)
        tasks = self.recorded(db)
        self.assertGreaterEqual(tasks, rows)
        self.assertLessEqual(tasks, total)
        return tasks

    def test_np_1_2_3_give_the_one_process_bytes(self):
        for name, doc in (("bifurcation", BIF), ("lyapunov", LYA), ("basin", BASIN),
                          ("control", CONTROL), ("control-rows", CONTROL_ROWS),
                          ("basin3", BASIN3)):
            spec = self.write(name + ".json", doc)
            ref = self.reference(spec)
            # (np, --threads): the default is 1 thread here (a bound or oversubscribed
            # rank); basin3 also at np 1 and 2 with 2 threads a rank
            runs = (((2, 0), (3, 0), (1, 2), (2, 2)) if name == "basin3" else
                    ((1, 0), (2, 0), (3, 0)))
            for n, k in runs:
                with self.subTest(kind=name, np=n, threads=k):
                    db = os.path.join(self.tmp, "%s-%d-%d.db" % (name, n, k))
                    p = self.mpirun(n, [spec, "--db", db] +
                                    (["--threads", str(k)] if k else []))
                    self.assertEqual(p.returncode, 0, p.stderr[-800:])
                    self.assertEqual(cut_cost(p.stdout), cut_cost(ref),
                                     "%s at np %d (threads %d) differs from the "
                                     "one-process run" % (name, n, k))
                    self.assertIn(b"units done", p.stderr)
                    if k:   # rank 0's count of what each thread ran
                        said = [(int(a), w, int(b), int(c)) for a, w, b, c in re.findall(
                            rb"(\d+) (units|settle tasks) ran on (\d+) of the (\d+) "
                            rb"compute threads", p.stderr)]
                        self.assertEqual([(w, c) for _, w, _, c in said],
                                         [(b"units", n * k), (b"settle tasks", n * k)],
                                         p.stderr[-800:])
                        if n == 1:   # both threads took slabs and settle tasks
                            self.assertEqual(said, [(3, b"units", 2, 2),
                                                    (BASIN3_SETTLE_TASKS, b"settle tasks",
                                                     2, 2)])
                    jobs, tasks = self.stored(db)
                    self.assertEqual(len(jobs), 1)
                    self.assertEqual(jobs[0][0], "done")
                    self.assertEqual(bytes(jobs[0][1]), p.stdout)
                    self.assertEqual(tasks, 0, "unit rows left after the result")
                    if n == 2 and not k:   # the store serves it like any job
                        q = harness.run_cli(["run", spec, "--db", db])
                        self.assertEqual(q.returncode, 0)
                        self.assertEqual(q.stdout, p.stdout)

    def test_lost_rank_then_restart(self):
        self.lost_rank_then_restart("long", LONG)

    def test_lost_rank_then_restart_control_scan(self):
        self.lost_rank_then_restart("control-long", CONTROL_LONG)

    def lost_rank_then_restart(self, name, doc):
        spec = self.write(name + ".json", doc)
        db = os.path.join(self.tmp, name + ".db")
        ref = self.reference(spec)
        tasks = self.kill_rank_1_after(spec, db, 2, 7)
        # the job's row: failed with the problem, as the daemon writes a failed job
        rows = self.job_row(db)
        self.assertEqual(len(rows), 1)
        job, status, error, progress, _ = rows[0]
        self.assertEqual(status, "failed")
        prob = json.loads(error)
        self.assertEqual(prob["type"].rsplit("/", 1)[1], "job-failed")
        self.assertEqual(prob["status"], 500)
        self.assertEqual(prob["instance"], "/v1/jobs/" + job)
        self.assertIn("stopped on signal 15", prob["detail"])
        self.assertIn("%d of 8 units recorded" % tasks, prob["detail"])
        self.assertAlmostEqual(progress, tasks / 8.0, delta=1e-12)
        p = self.mpirun(2, [spec, "--db", db])
        self.assertEqual(p.returncode, 0, p.stderr[-800:])
        self.assertIn(("%d of 8 units recorded by an earlier run; running the other %d"
                       % (tasks, 8 - tasks)).encode(), p.stderr)
        self.assertEqual(cut_cost(p.stdout), cut_cost(ref),
                         "the restarted run differs from the one-process run")
        self.assertEqual([r[1] for r in self.job_row(db)], ["done"])

    def test_basin_lost_rank_then_restart(self):
        # np 2, killed once 1 of the 3 slabs is recorded (rank 1 is then computing one,
        # or idle while rank 0 maps and settles); restarted at np 2 from the records
        spec = self.write("basin3.json", BASIN3)
        db = os.path.join(self.tmp, "basin3.db")
        ref = self.reference(spec)
        tasks = self.kill_rank_1_after(spec, db, 1, 3 + BASIN3_SETTLE_TASKS, said=False,
                                       np=2, ref=ref)
        if tasks is not None:
            tasks = self.recorded(db, below=3)   # the slabs (settle tasks may follow)
        p = self.mpirun(2, [spec, "--db", db])
        self.assertEqual(p.returncode, 0, p.stderr[-800:])
        if tasks is not None:
            self.assertIn(("%d of 3 units recorded by an earlier run; running the other %d"
                           % (tasks, 3 - tasks)).encode(), p.stderr)
        self.assertEqual(cut_cost(p.stdout), cut_cost(ref),
                         "the restarted basin run differs from the one-process run")

    def test_basin_settling_lost_rank_rank_0_killed_then_restart(self):
        # np 2, rank 1 killed once the 3 slabs and the first settle task (round 1 has 1)
        # are recorded; then np 2 again, its row watched through a daemon on the store
        # while it runs, and rank 0 SIGKILLed (no handler runs); then np 1 goes on from
        # the recorded slabs and settle tasks
        spec = self.write("basin3.json", BASIN3)
        db = os.path.join(self.tmp, "basin3-settle.db")
        ref = self.reference(spec)
        # (rank 0 pausing 2 s before each settling round: the kill lands in the pause
        # before round 2, where a quiet machine had finished the job)
        tasks = self.kill_rank_1_after(spec, db, 4, 3 + BASIN3_SETTLE_TASKS, said=False,
                                       np=2, ref=ref, env={"GIMBAL_MPI_TEST_PAUSE_MS":
                                                           "2000"})
        if tasks is None:   # rank 0 finished first: nothing recorded to go on from
            return
        d = harness.Daemon(self, workers=1, tmpdir=self.tmp, db=db)
        d.start()
        job = self.job_row(db)[0][0]
        doc = d.status(job)
        self.assertEqual(doc["status"], "failed")
        self.assertNotIn("owner", doc)
        # SIGTERM in the round's loop, or outside it (the handler exits at once: the
        # daemon finds rank 0 gone)
        self.assertTrue(re.search(r"in settling round \d+ with", doc["error"]["detail"]) or
                        "was lost: its process is gone" in doc["error"]["detail"],
                        doc["error"]["detail"])
        rank0, prob, out = self.kill_rank_0_while_watched(spec, db, d, job)
        print("\n  rank 0 of the watched run: %s" % ("killed, the row lost" if out is None
                                                   else "finished first"))
        if out is None:
            self.assertEqual(prob["status"], 500)
            self.assertEqual(prob["type"].rsplit("/", 1)[1], "job-failed")
            self.assertEqual(prob["instance"], "/v1/jobs/" + job)
            self.assertIn("(mpi pid %d on " % rank0, prob["detail"])
            self.assertIn("was lost: its process is gone", prob["detail"])
            tasks = self.recorded(db)   # the second run may have recorded some too
            self.assertIn("holds %d finished task" % tasks, prob["detail"])
            p = self.mpirun(1, [spec, "--db", db])
            self.assertEqual(p.returncode, 0, p.stderr[-800:])
            self.assertIn(b"3 of 3 units recorded by an earlier run", p.stderr)
            said = re.findall(rb"settling round \d+: (\d+) of \d+ tasks recorded by an "
                              rb"earlier run", p.stderr)
            self.assertEqual(sum(int(k) for k in said), tasks - 3, p.stderr[-800:])
            out = p.stdout
        self.assertEqual(cut_cost(out), cut_cost(ref),
                         "the restarted basin run differs from the one-process run")
        self.assertEqual([r[1] for r in self.job_row(db)], ["done"])
        self.assertEqual(d.status(job)["status"], "done")
        self.assertNotIn("through the launcher", d.stderr_text())

    def test_basin_daemon_killed_in_settling_then_mpi(self):
        # The daemon records a basin job's slabs and its settling rounds' tasks under the
        # keys and in the bytes of this run (api.h GB_JOB_ROUND_KEY): killed with SIGKILL
        # in its settling (once a settle task row is written), `gimbal run --mpi` at np 2
        # on its store takes them all and gives the one-process bytes.
        spec = self.write("basin20.json", BASIN20)
        db = os.path.join(self.tmp, "daemon.db")
        d = harness.Daemon(self, workers=1, db=db).start()
        _, _, doc = d.submit(BASIN20)
        deadline = time.monotonic() + 300
        while self.recorded(db) - self.recorded(db, below=8) == 0:
            self.assertLess(time.monotonic(), deadline, "no settle task recorded in 300 s")
            self.assertIn(d.status(doc["id"])["status"], ("queued", "running"))
            time.sleep(0.01)
        d.kill9()
        rows = self.recorded(db) - self.recorded(db, below=8)
        p = self.mpirun(2, [spec, "--db", db])
        self.assertEqual(p.returncode, 0, p.stderr[-1500:])
        self.assertEqual(cut_cost(p.stdout), cut_cost(self.reference(spec)),
                         "the MPI run from the daemon's records differs from one process")
        self.assertIn(b"8 of 8 units recorded by an earlier run", p.stderr)
        said = re.findall(rb"settling round \d+: (\d+) of \d+ tasks recorded by an "
                          rb"earlier run", p.stderr)
        self.assertEqual(sum(int(x) for x in said), rows,
                         "every settle task the daemon recorded is taken:\n%s"
                         % p.stderr.decode(errors="replace")[-1500:])
        print("\n  basin job, daemon killed in its settling: gimbal run --mpi -np 2 took "
              "its 8 slabs and %d settle tasks (rounds %s), the one-process bytes"
              % (rows, [int(x) for x in said]))

    def kill_rank_0_while_watched(self, spec, db, d, job):
        """Run spec at np 2 on a store whose units are recorded, with daemon d on it; once
        d shows the job running under rank 0, POST the spec (202, running, nothing
        queued) and DELETE it (409), then SIGKILL rank 0. (rank 0's pid, the job's problem
        as d shows it, None), or (pid, None, the result) when the run ended first."""
        # rank 0 sleeps 2 s before each settling round (a hook for the tests): the job's
        # settling takes milliseconds, so a quiet machine finished it before the kill);
        # mpirun's SIGKILL timeout back to 1 s: rank 0 is killed outright, nothing to
        # wait for, and with 10 s mpirun took 20 s to end rank 1 and itself
        env = dict(mpi_env(), GIMBAL_MPI_TEST_PAUSE_MS="2000",
                   OMPI_MCA_odls_base_sigkill_timeout="1")
        proc = subprocess.Popen(mpirun_cmd(2, [spec, "--db", db]), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, env=env,
                                stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            deadline = time.time() + 90
            rank0 = None
            while rank0 is None and time.time() < deadline and proc.poll() is None:
                rank0 = self.rank_pid(proc.pid, 0)
                time.sleep(0.01)
            self.assertIsNotNone(rank0, "rank 0 not found")
            owner = "mpi pid %d on " % rank0
            doc, events, stream, watched = None, [], None, None
            while time.time() < deadline and proc.poll() is None:
                doc = d.status(job)
                if doc["status"] == "running" and doc.get("owner", "").startswith(owner):
                    break
                time.sleep(0.02)
            if proc.poll() is None:
                self.assertEqual(doc["status"], "running", doc)
                self.assertTrue(doc["owner"].startswith(owner), doc)
                self.assertIsNotNone(doc["heartbeat_at"])
                self.assertIsNone(doc["error"])
                watched = doc
                st, _, again = d.submit(BASIN3)
                if proc.poll() is None:   # (the run may end meanwhile: done, 200)
                    self.assertEqual((st, again["status"], again.get("owner")),
                                     (202, "running", doc["owner"]), again)
                    st, _, no = d.json("DELETE", "/v1/jobs/" + job)
                    if proc.poll() is None:
                        self.assertEqual((st, no["job_status"]), (409, "running"), no)
                        self.assertIn(doc["owner"], no["detail"])
                        # an event stream opened now ends when the row does
                        stream = threading.Thread(target=lambda: events.append(
                            d.events(job, timeout=120)), daemon=True)
                        stream.start()
                        time.sleep(0.3)
                        try:
                            os.kill(rank0, signal.SIGKILL)
                        except ProcessLookupError:
                            pass   # rank 0 finished meanwhile: the run's end decides
            out, _ = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        # rank 0 owns the row before it computes: the daemon saw it running
        self.assertIsNotNone(watched, "the daemon never showed the job running under %s"
                             % owner)
        if proc.returncode == 0:
            return rank0, None, out
        self.assertEqual(out, b"")
        doc = d.status(job)
        self.assertEqual(doc["status"], "failed", doc)
        self.assertNotIn("owner", doc)
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % job)
        self.assertEqual(st, 409)
        if stream is not None:   # the stream: running under the owner, then failed
            stream.join(30)
            self.assertEqual(len(events), 1, "the event stream did not end")
            evs = events[0][2]
            first, last = json.loads(evs[0][1]), json.loads(evs[-1][1])
            self.assertEqual((evs[0][0], first["status"], first.get("owner")),
                             ("status", "running", watched["owner"]), evs[0])
            self.assertEqual((evs[-1][0], last["status"]), ("end", "failed"), evs[-1])
        return rank0, doc["error"], None

    @staticmethod
    def rank_pid(mpirun_pid, rank):
        """The pid of MPI rank `rank` among mpirun's children."""
        for name in os.listdir("/proc"):
            if not name.isdigit():
                continue
            try:
                with open("/proc/%s/stat" % name) as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
                if ppid != mpirun_pid:
                    continue
                with open("/proc/%s/environ" % name, "rb") as f:
                    env = f.read().split(b"\0")
            except (OSError, ValueError, IndexError):
                continue
            if ("OMPI_COMM_WORLD_RANK=%d" % rank).encode() in env:
                return int(name)
        return None

    def test_failing_unit_fails_the_run(self):
        spec = self.write("fail.json", FAIL)
        db = os.path.join(self.tmp, "fail.db")
        one = harness.run_cli(["run", "--no-cache", "--workers", "1", spec])
        self.assertEqual(one.returncode, 1)
        want = json.loads(one.stderr.strip().splitlines()[-1])
        p = self.mpirun(3, [spec, "--db", db])
        self.assertEqual(p.returncode, 1, p.stderr[-800:])
        self.assertEqual(p.stdout, b"")
        self.assertIn(b"unit 2 failed", p.stderr)
        # mpirun adds its own lines after rank 0's
        got = json.loads([ln for ln in p.stderr.splitlines()
                          if ln.startswith(b'{"type"')][-1])
        self.assertEqual(got, want, "the failing unit's problem")
        self.assertEqual(got["type"].rsplit("/", 1)[1], "job-failed")
        _, tasks = self.stored(db)
        self.assertLessEqual(tasks, 2)
        # the job's row: failed with that problem, as the daemon writes a failed job
        rows = self.job_row(db)
        self.assertEqual(len(rows), 1)
        job, status, error, progress, result = rows[0]
        self.assertEqual(status, "failed")
        self.assertIsNone(result)
        stored = json.loads(error)
        self.assertEqual(stored.pop("instance"), "/v1/jobs/" + job)
        self.assertEqual(stored, want, "the stored problem")
        self.assertAlmostEqual(progress, tasks / 3.0, delta=1e-12)
        # a daemon on the store serves it as failed
        d = harness.Daemon(self, workers=1, tmpdir=self.tmp, db=db)
        d.start()
        st, _, body = d.request("GET", "/v1/jobs/" + job)
        self.assertEqual(st, 200)
        doc = json.loads(body)
        self.assertEqual(doc["status"], "failed")

    def test_launcher(self):
        # the daemon strips OMPI_* from the launched run: root-safety and the container
        # settings go on the mpirun command line; leak checks off as in mpi_env
        launcher = ("env ASAN_OPTIONS=detect_leaks=0 mpirun --allow-run-as-root "
                    "--oversubscribe --mca btl self,vader "
                    "--mca btl_vader_single_copy_mechanism none -np 3")
        d = harness.Daemon(self, workers=2, tmpdir=self.tmp,
                           extra=["--launcher", launcher, "--launch-min-units", "4"])
        d.start()
        # three times LONG's periods: at 300 (with the tangent kernel's vector step
        # control) a quiet machine ran the launched job in 0.6 s, before the daemon was
        # seen running it with progress
        launched = dict(LONG, periods=3 * LONG["periods"])
        ref = self.reference(self.write("long.json", launched))
        _, _, doc = d.submit(launched)
        job = doc["id"]
        run = d.wait_until(job, lambda s: s["status"] == "running" and s["progress"] > 0,
                           60, "running with progress > 0")
        self.assertLess(run["progress"], 1)
        # the values of the units the launched run recorded are listed at /partial
        # while it runs (each once)
        items, nxt = [], 0
        while True:
            st, _, pd = d.json("GET", "/v1/jobs/%s/partial?from=%d" % (job, nxt))
            self.assertEqual(st, 200, pd)
            if pd["status"] != "running":
                break
            items += pd["items"]
            nxt = pd["next"]
            time.sleep(0.1)
        self.assertEqual(d.wait_final(job, 120)["status"], "done")
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % job)
        self.assertEqual(st, 200)
        self.assertEqual(cut_cost(body), cut_cost(ref),
                         "the launched job's result differs from the local run's")
        res = json.loads(body)
        idx = [it["index"] for it in items]
        self.assertGreater(len(idx), 0, "no value listed while the launched run ran")
        self.assertEqual(len(idx), len(set(idx)), "a value listed twice: %r" % idx)
        for it in items:
            k = it["index"]
            self.assertEqual((it["value"], it["exponents"], it["error"]),
                             (res["values"][k], res["exponents"][k], res["error"][k]),
                             "listed value %d" % k)
        print("\n  launched sweep: %d of %d values listed while it ran"
              % (len(idx), len(res["values"])))
        self.assertIn("through the launcher (8 units)", d.stderr_text())
        # below the size: the workers
        small_ref = self.reference(self.write("lya.json", LYA))
        _, _, doc = d.submit(LYA)
        self.assertEqual(d.wait_final(doc["id"], 60)["status"], "done")
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % doc["id"])
        self.assertEqual(cut_cost(body), cut_cost(small_ref))
        self.assertNotIn("through the launcher (3 units)", d.stderr_text())
        # cancel kills the launched run
        other = json.loads(json.dumps(LONG))
        # ten times LONG's work (about 10 s of CPU on one core), so that the run is still
        # going when the DELETE comes (at 301 periods a quiet machine finished it first)
        other["periods"] = 3001
        _, _, doc = d.submit(other)
        job = doc["id"]
        d.wait_until(job, lambda s: s["status"] == "running", 60, "running")
        time.sleep(0.5)
        pids = self.launched_pids(d.proc.pid)
        self.assertTrue(pids, "no launched process under the daemon")
        st, _, _ = d.request("DELETE", "/v1/jobs/%s" % job)
        self.assertIn(st, (200, 202, 204))
        t0 = time.time()
        self.assertEqual(d.wait_final(job, 10)["status"], "cancelled")
        self.assertLess(time.time() - t0, 5.0)
        for pid in pids:
            self.assertFalse(os.path.exists("/proc/%d" % pid) and
                             "zombie" not in self.proc_state(pid),
                             "launched process %d still alive" % pid)

    @staticmethod
    def proc_state(pid):
        try:
            with open("/proc/%d/status" % pid) as f:
                return f.read().lower()
        except OSError:
            return "zombie"

    @staticmethod
    def launched_pids(root):
        """Every descendant of root."""
        children = {}
        for name in os.listdir("/proc"):
            if name.isdigit():
                try:
                    with open("/proc/%s/stat" % name) as f:
                        ppid = int(f.read().rsplit(")", 1)[1].split()[1])
                except (OSError, ValueError, IndexError):
                    continue
                children.setdefault(ppid, []).append(int(name))
        out, todo = [], [root]
        while todo:
            for c in children.get(todo.pop(), []):
                out.append(c)
                todo.append(c)
        return out


if __name__ == "__main__":
    g = next((sys.argv[i + 1] for i, a in enumerate(sys.argv[:-1]) if a == "--gimbal"),
             harness.GIMBAL)
    # the sanitizer build computes about 4 times slower: shorter units for the long job
    # (still 8 of them, still long enough to be killed midway)
    ldd = subprocess.run(["ldd", g], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    if b"libasan" in ldd.stdout:
        LONG["periods"] = 100
    probe = subprocess.run([g, "run", "--mpi", "--help"], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE)
    if probe.returncode == 2 and b"built without MPI" in probe.stderr:
        sys.stderr.write("test_mpi: SKIPPED: this gimbal was built without MPI "
                         "(deploy/install-deps.sh installs Open MPI)\n")
        sys.exit(77)
    if shutil.which("mpirun") is None:
        sys.stderr.write("test_mpi: gimbal has MPI but mpirun is not on PATH\n")
        sys.exit(1)
    harness.main()
