#!/usr/bin/env python3
"""
test_run.py: `gimbal run spec.json` and the daemon give the same bytes and share the cache.

- a daemon computes a spec; `gimbal run spec.json --db <its db>` prints exactly the bytes
  of GET /v1/jobs/{id}/result (taken from the cache);
- the reverse: `gimbal run` on a fresh database first, then a daemon on that database:
  POST is a cache hit and GET result equals the run's stdout;
- `gimbal run --no-cache` computes the same numbers without a database;
- a bad spec: exit status 2, stdout empty, a problem document on stderr;
- progress on stderr: plain lines when stderr is a pipe (one per tenth, none in the first
  2 s, the last "100% ..., done"), a bar redrawn in place on a terminal (a pty), none with
  --progress none; the fractions never go back and stdout is the same bytes in each mode.

    python3 tests/integration/test_run.py --gimbal build/it/gimbal
"""

import json
import math
import os
import pty
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

SPEC = {"kind": "simulate", "model": {"gamma": 2.9}, "initial": [0.5, 2.0, 0.1],
        "t_end": 523.5987755982989,
        "integrator": {"method": "dopri5", "rtol": 1e-9, "atol": 1e-11},
        "output": {"max_points": 300}}


class Run(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="gimbal-run-")
        self.addCleanup(shutil.rmtree, self.tmp, True)

    def write(self, name, text):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def run_ok(self, args):
        p = harness.run_cli(args)
        self.assertEqual(p.returncode, 0, "gimbal %s: rc %d, stderr %r"
                         % (" ".join(args), p.returncode, p.stderr[-500:]))
        return p

    def test_run_reads_daemon_cache(self):
        d = harness.Daemon(self, workers=2, tmpdir=self.tmp).start()
        _, _, doc = d.submit(SPEC)
        self.assertEqual(d.wait_final(doc["id"], 60)["status"], "done")
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % doc["id"])
        self.assertEqual(st, 200)
        spec = self.write("spec.json", json.dumps(SPEC, indent=2))
        # with the daemon still running (WAL: a reader beside the writer) ...
        p = self.run_ok(["run", spec, "--db", d.db])
        self.assertEqual(p.stdout, body, "gimbal run output differs from GET result")
        # ... and after it stopped
        self.assertEqual(d.stop(), 0)
        p = self.run_ok(["run", spec, "--db", d.db])
        self.assertEqual(p.stdout, body)

    def test_run_first_then_daemon(self):
        db = os.path.join(self.tmp, "fresh.db")
        spec = self.write("spec.json", json.dumps(SPEC))
        p = self.run_ok(["run", spec, "--db", db])
        out = p.stdout
        r = json.loads(out)
        self.assertEqual(r["kind"], "simulate")
        self.assertLessEqual(len(r["x"]), 300)
        # a second run is answered from the cache: the same bytes, wall time included
        self.assertEqual(self.run_ok(["run", spec, "--db", db]).stdout, out)
        d = harness.Daemon(self, workers=1, db=db, tmpdir=self.tmp).start()
        st, _, doc = d.submit(SPEC)
        self.assertEqual(st, 200, "POST after gimbal run is not a cache hit: %r" % doc)
        self.assertTrue(doc["cached"])
        self.assertEqual(doc["status"], "done")
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % doc["id"])
        self.assertEqual(st, 200)
        self.assertEqual(body, out, "GET result differs from the gimbal run output")
        self.assertEqual(d.stop(), 0)

    def test_run_while_the_daemon_has_it_queued(self):
        # `gimbal run` stores a result for a job the daemon has queued: the daemon then
        # serves that result and does not run the job again
        d = harness.Daemon(self, workers=1, tmpdir=self.tmp).start()
        _, _, a = d.submit(harness.long_spec(5000.0))
        d.wait_running(a["id"])
        st, _, b = d.submit(SPEC)
        self.assertEqual((st, b["status"]), (202, "queued"))
        spec = self.write("spec.json", json.dumps(SPEC))
        out = self.run_ok(["run", spec, "--db", d.db]).stdout
        doc = d.status(b["id"])
        self.assertEqual(doc["status"], "done", doc)
        st, _, body = d.request("GET", "/v1/jobs/%s/result" % b["id"])
        self.assertEqual(st, 200)
        self.assertEqual(body, out)
        st, _, again = d.submit(SPEC)
        self.assertEqual(st, 200)
        self.assertTrue(again["cached"])
        # free the worker; the stale queue entry of b must not run it again
        d.request("DELETE", "/v1/jobs/" + a["id"])
        self.assertEqual(d.wait_final(a["id"], 5)["status"], "cancelled")
        _, _, c = d.submit({"kind": "simulate", "t_end": 70.0})
        self.assertEqual(d.wait_final(c["id"], 30)["status"], "done")
        self.assertEqual(d.request("GET", "/v1/jobs/%s/result" % b["id"])[2], out,
                         "the daemon replaced the result stored by gimbal run")
        m = harness.parse_prometheus(d.request("GET", "/metrics")[2].decode())
        self.assertEqual(harness.metric(m, "gimbal_queue_depth"), 0)
        self.assertEqual(d.stop(), 0)

    def test_no_cache(self):
        spec = self.write("spec.json", json.dumps(SPEC))
        cwd = os.path.join(self.tmp, "cwd")
        os.mkdir(cwd)
        p = harness.run_cli(["run", "--no-cache", spec], cwd=cwd)
        self.assertEqual(p.returncode, 0, p.stderr[-500:])
        a = json.loads(p.stdout)
        self.assertEqual(os.listdir(cwd), [], "--no-cache wrote files")
        db = os.path.join(self.tmp, "c.db")
        b = json.loads(self.run_ok(["run", spec, "--db", db]).stdout)
        # the same computation: the numbers agree exactly, only the cost may differ
        for k in ("t", "x", "poincare", "poincare_t", "invariants"):
            self.assertEqual(a[k], b[k], k)
        self.assertEqual(a["accuracy"]["method"], "dopri5")

    def test_bad_spec_exit_2(self):
        cases = [
            ('{"kind": "simulate", "model": {"gamma": "x"}}', 422, "/model/gamma"),
            ('{"kind": "simulate", "foo": 1}', 422, "/foo"),
            ('{"kind": "nonsense"}', 422, "/kind"),
            ("this is not json", 400, None),
        ]
        db = os.path.join(self.tmp, "bad.db")
        for i, (text, status, pointer) in enumerate(cases):
            spec = self.write("bad%d.json" % i, text)
            p = harness.run_cli(["run", spec, "--db", db])
            self.assertEqual(p.returncode, 2, "%s: rc %d" % (text, p.returncode))
            self.assertEqual(p.stdout, b"", text)
            prob = json.loads(p.stderr)
            for k in ("type", "title", "status", "detail"):
                self.assertIn(k, prob)
            self.assertEqual(prob["status"], status, prob)
            if pointer:
                self.assertEqual(prob.get("pointer"), pointer, prob)

    # A follow sweep of about 4 s on one thread (41 values x 264 periods).
    SLOW = {"kind": "bifurcation", "parameter": "gamma", "from": 2.5, "to": 3.1, "count": 41,
            "mode": "follow", "initial": [1, 3, 0], "transient_periods": 200,
            "sample_periods": 64}

    def test_progress_lines_simulate_stage(self):
        # simulate's lines name the stage and the period reached: the transient below
        # 50 T, the recording from 50 T to 100 T (1e6 RK4 steps, then the estimate's
        # companion over 25 T at half the step)
        self.addCleanup(os.environ.pop, "GIMBAL_PROGRESS_QUIET_MS", None)
        os.environ["GIMBAL_PROGRESS_QUIET_MS"] = "0"
        T = 2 * math.pi / 0.12
        spec = self.write("sim.json", json.dumps(
            {"kind": "simulate", "t_end": 100 * T, "transient": 50 * T,
             "integrator": {"method": "rk4", "h": T / 10000}}))
        p = self.run_ok(["run", spec, "--no-cache"])
        lines = p.stderr.decode().strip().splitlines()
        print("\n  lines: %s" % " | ".join(lines))
        seen = []
        for ln in lines[:-1]:
            m = re.search(r", (transient|recording|error estimate) at period ([\d.]+)$", ln)
            self.assertIsNotNone(m, ln)
            stage, per = m.group(1), float(m.group(2))
            lo, hi = {"transient": (0, 50.05), "recording": (49.95, 100.05),
                      "error estimate": (0, 25.05)}[stage]
            self.assertTrue(lo <= per <= hi, ln)
            seen.append(stage)
        self.assertGreater(len(seen), 0, lines)
        order = ["transient", "recording", "error estimate"]
        self.assertEqual([order.index(a) for a in seen], sorted(order.index(a) for a in seen),
                         "the stages came out of order: %r" % seen)

    def test_progress_lines_bar_none(self):
        # The pauses shortened (lines from the start instead of after 2 s, the bar redrawn
        # every 10 ms instead of 200), so that the checks hold on a machine of any speed.
        for k, v in (("GIMBAL_PROGRESS_QUIET_MS", "0"), ("GIMBAL_PROGRESS_BAR_MS", "10")):
            self.addCleanup(os.environ.pop, k, None)
            os.environ[k] = v
        spec = self.write("slow.json", json.dumps(self.SLOW))
        args = ["run", spec, "--no-cache", "--workers", "1"]
        p = self.run_ok(args)
        lines = p.stderr.decode().strip().splitlines()
        print("\n  lines: %s" % " | ".join(lines))
        self.assertGreaterEqual(len(lines), 2, lines)
        fr = []
        for ln in lines:
            m = re.match(r"^gimbal run: +(\d+)% after ([\d.]+) s", ln)
            self.assertIsNotNone(m, ln)
            fr.append(int(m.group(1)))
        self.assertEqual(fr, sorted(fr), "progress went back: %r" % fr)
        self.assertTrue(lines[-1].startswith("gimbal run: 100% after") and lines[-1].endswith(", done"), lines[-1])
        # the stage the sweep's task reports, with the gamma it is at (on the swept range)
        at = [float(m.group(1)) for m in (re.search(r", sweep at gamma ([\d.]+)$", ln)
                                          for ln in lines[:-1]) if m]
        self.assertGreater(len(at), 0, lines)
        self.assertEqual(at, sorted(at), "gamma went back: %r" % at)
        self.assertTrue(all(2.5 <= g <= 3.1 for g in at), at)
        # a bar on a terminal: stderr a pty
        # (the pty is drained while the run goes on: a full pty buffer would block the
        # child's stderr and stall the run)
        master, slave = pty.openpty()
        got = []

        def drain():
            while True:
                try:
                    chunk = os.read(master, 65536)
                except OSError:
                    break
                if not chunk:
                    break
                got.append(chunk)

        reader = threading.Thread(target=drain, daemon=True)
        reader.start()
        q = subprocess.run([harness.GIMBAL] + args, stdout=subprocess.PIPE, stderr=slave, timeout=60)
        os.close(slave)
        reader.join(10)
        out = b"".join(got)
        os.close(master)
        self.assertEqual(q.returncode, 0)
        bars = [b for b in out.decode().split("\r") if b.startswith("gimbal run: [")]
        self.assertGreaterEqual(len(bars), 5, "bar redraws: %r" % out[:300])
        pct = [float(re.search(r"\] +([\d.]+)%", b).group(1)) for b in bars]
        self.assertEqual(pct, sorted(pct), "the bar went back")
        self.assertEqual(pct[-1], 100.0)
        self.assertTrue(out.decode().endswith("\n"), "the bar's line is ended")
        # none: nothing on stderr; every mode prints the same result bytes
        r = self.run_ok(args + ["--progress", "none"])
        self.assertEqual(r.stderr, b"")
        def numbers(b):
            doc = json.loads(b)
            doc.pop("cost")          # wall times differ from run to run
            return doc
        self.assertEqual(numbers(r.stdout), numbers(p.stdout))
        self.assertEqual(numbers(q.stdout), numbers(p.stdout))
        bad = harness.run_cli(args + ["--progress", "loud"])
        self.assertEqual(bad.returncode, 2)

    def test_missing_file_fails(self):
        p = harness.run_cli(["run", os.path.join(self.tmp, "nope.json"), "--no-cache"])
        self.assertNotEqual(p.returncode, 0)
        self.assertEqual(p.stdout, b"")
        self.assertTrue(p.stderr)


if __name__ == "__main__":
    harness.main()
