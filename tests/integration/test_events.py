#!/usr/bin/env python3
"""
test_events.py: GET /v1/jobs/{id}/events (Server-Sent Events).

A job of a few seconds streams `progress` events (0 <= progress <= 1, non-decreasing) and
a final `end` event with status done, then the server closes the stream. Each progress
event carries elapsed_s (since the job started, non-decreasing) and eta_s (null, or >= 0),
the stage and the period reached in the run in progress: a simulate job's main run
("recording", its period never going back, within t_end / T) then its "error estimate";
a control job's "uncontrolled run" and "controlled run" within their periods.
An ihb continuation, whose own estimate of the work grows as it finds branches (it used to
go 0.17 -> 0.12 -> 1), streams non-decreasing progress too. The stream of a job that is
already done gives `status` and `end` at once and closes.

A sweep's finished values while it runs (GET /v1/jobs/{id}/partial?from=k): a long follow
bifurcation sweep lists values while it runs (then it is cancelled), each once and in
order, each equal to what a job of those first values holds for it (the same doubles:
points, period, winding); its progress events name the stage "sweep" and the swept
gamma, which never goes back on an upward sweep. A fixed lyapunov sweep's items (groups run on two workers, in any order) are
the result's exponents. A bad `from` is a 400 naming it, an unknown id 404, an ended job
has no items.

    python3 tests/integration/test_events.py --gimbal build/it/gimbal
"""

import json
import os
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

T = 2 * 3.141592653589793 / 0.12        # the forcing period at the paper's eta


def end_status(tc, data):
    doc = json.loads(data)
    tc.assertIsInstance(doc, dict, "end event data %r" % data)
    tc.assertIn("status", doc, "end event data %r" % data)
    return doc["status"]


class Events(unittest.TestCase):
    def setUp(self):
        self.d = harness.Daemon(self, workers=2).start()

    def check_stream_headers(self, st, hdr):
        self.assertEqual(st, 200)
        self.assertEqual(hdr.get("content-type", "").split(";")[0].strip(),
                         "text/event-stream")
        self.assertIn("no-cache", hdr.get("cache-control", ""))

    def test_progress_then_end(self):
        spec = harness.long_spec(3000.0)            # 1.5e7 RK4 steps: a few seconds
        _, _, doc = self.d.submit(spec)
        job = doc["id"]
        st, hdr, events, took = self.d.events(job, timeout=60)
        self.check_stream_headers(st, hdr)
        names = [e for e, _, _ in events]
        print("\n  %d events in %.2f s: %s" % (len(events), took,
                                                 " ".join(sorted(set(names)))))
        progress, elapsed, stages = [], [], []
        for e, data, _ in events:
            self.assertIn(e, ("status", "progress", "end"), "unknown event %r" % e)
            if e == "progress":
                ev = json.loads(data)
                p = ev["progress"]
                self.assertTrue(isinstance(p, (int, float)) and 0 <= p <= 1, p)
                progress.append(p)
                self.assertGreaterEqual(ev["elapsed_s"], 0, ev)
                self.assertTrue(ev["eta_s"] is None or ev["eta_s"] >= 0, ev)
                elapsed.append(ev["elapsed_s"])
                # simulate's stages (no transient here: the main run records from 0)
                # and the period reached in the run in progress: the main run's up to
                # t_end / T, the error estimate's (prefix: its own run) up to as far
                self.assertIn(ev["stage"], ("recording", "error estimate"), ev)
                self.assertTrue(0 <= ev["period"] <= 3000.0 / T + 0.01, ev)
                stages.append((ev["stage"], ev["period"]))
            elif e == "status":
                harness.check_status_doc(self, json.loads(data), "status event", with_spec=False)
        self.assertGreaterEqual(len(progress), 1, "no progress event: %r" % names)
        for a, b in zip(progress, progress[1:]):
            self.assertLessEqual(a, b, "progress went down: %r" % progress)
        for a, b in zip(elapsed, elapsed[1:]):
            self.assertLessEqual(a, b, "elapsed_s went down: %r" % elapsed)
        self.assertEqual(names[-1], "end", "last event is not end: %r" % names)
        self.assertEqual(names.count("end"), 1)
        self.assertEqual(end_status(self, events[-1][1]), "done")
        print("  progress: %d events, %.3f .. %.3f" % (len(progress), progress[0], progress[-1]))
        rec = [q for st_, q in stages if st_ == "recording"]
        self.assertEqual(rec, sorted(rec), "the main run's period went back: %r" % stages)
        # the estimate follows the main run: no recording after it
        names_ = [st_ for st_, _ in stages]
        if "error estimate" in names_:
            self.assertNotIn("recording", names_[names_.index("error estimate"):], stages)
        print("  stages: %s" % " ".join("%s@%.1f" % (a, b) for a, b in stages[::max(1, len(stages) // 6)]))
        # the stream closed because the job ended
        self.assertEqual(self.d.status(job)["status"], "done")

    def test_control_stages_and_periods(self):
        # a constant torque from 100 T on for 500 T (about 0.4 s of CPU a run, the two
        # runs on the two workers): every progress event names one of the two runs and
        # the period it reached, within the runs' 600 T, and an ETA (null or >= 0)
        spec = {"kind": "control", "periods": 500, "transient_periods": 100,
                "strategy": {"type": "constant_torque", "value": 0.05, "t_on_periods": 100}}
        _, _, doc = self.d.submit(spec)
        st, _, events, _ = self.d.events(doc["id"], timeout=120)
        self.assertEqual(st, 200)
        self.assertEqual(end_status(self, events[-1][1]), "done")
        prog = [json.loads(d) for e, d, _ in events if e == "progress"]
        self.assertGreaterEqual(len(prog), 1, events[:3])
        for ev in prog:
            self.assertIn(ev["stage"], ("uncontrolled run", "controlled run"), ev)
            self.assertTrue(ev["period"] is not None and 0 <= ev["period"] <= 600, ev)
            self.assertIn("eta_s", ev)
            self.assertTrue(ev["eta_s"] is None or ev["eta_s"] >= 0, ev)
        for a, b in zip(prog, prog[1:]):
            self.assertLessEqual(a["progress"], b["progress"])
        print("\n  control: %s" % " | ".join("%s %.0f" % (ev["stage"], ev["period"])
                                             for ev in prog[::max(1, len(prog) // 6)]))

    def test_continuation_progress_never_goes_back(self):
        # Fig. 11's branches (tests/figures/specs/ihbcont_plus.json, max_points 3 for a
        # fresh id): about 5 s, branches switched onto at two doublings
        spec = {"kind": "ihb", "method": "shooting", "model": {"gamma": 2.95}, "q": 1,
                "max_points": 3, "initial": [0.138368065702, 0.428467378894, 0.33282589323],
                "continuation": {"from": 2.86, "to": 3.1, "max_period": 4}}
        _, _, doc = self.d.submit(spec)
        st, _, events, _ = self.d.events(doc["id"], timeout=120)
        self.assertEqual(st, 200)
        progress = [json.loads(d)["progress"] for e, d, _ in events if e == "progress"]
        self.assertGreaterEqual(len(progress), 3, progress)
        for a, b in zip(progress, progress[1:]):
            self.assertLessEqual(a, b, "progress went down: %r" % progress)
        self.assertEqual(end_status(self, events[-1][1]), "done")
        print("\n  continuation progress: %s" % " ".join("%.3f" % p for p in progress[::max(1, len(progress) // 8)]))

    def poll_partial(self, job, every=0.1, timeout=120):
        """Poll /partial from the last next until the job ends: (items, items seen while
        running, progress events)."""
        items, early, nxt = [], 0, 0
        out = []
        watcher = threading.Thread(target=lambda: out.append(self.d.events(job, timeout)))
        watcher.start()
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            st, _, doc = self.d.json("GET", "/v1/jobs/%s/partial?from=%d" % (job, nxt))
            self.assertEqual(st, 200, doc)
            self.assertEqual(doc["from"], nxt)
            self.assertGreaterEqual(doc["next"], nxt)
            self.assertEqual(doc["next"] - nxt, len(doc["items"]), doc["next"])
            self.assertFalse(doc["truncated"])
            items += doc["items"]
            if doc["status"] == "running":
                early += len(doc["items"])
            nxt = doc["next"]
            if doc["status"] in harness.FINAL:
                break
            time.sleep(every)
        watcher.join(timeout)
        self.assertTrue(out, "the event stream did not end")
        progress = [json.loads(d) for e, d, _ in out[0][2] if e == "progress"]
        return items, early, progress

    def test_partial_values_of_a_running_sweep(self):
        # a follow sweep of 201 listed values (minutes): watched until 4 values are
        # listed while it runs, then cancelled; a follow sweep's value k depends on
        # values 0..k only, so a second job of the first 4 values is the reference
        values = [2.5 + 0.003 * k for k in range(201)]
        spec = {"kind": "bifurcation", "parameter": "gamma", "values": values,
                "mode": "follow", "transient_periods": 100, "sample_periods": 16}
        _, _, doc = self.d.submit(spec)
        job, items, nxt, out = doc["id"], [], 0, []
        watcher = threading.Thread(target=lambda: out.append(self.d.events(job, 120)))
        watcher.start()
        deadline = time.monotonic() + 90
        while len(items) < 4 and time.monotonic() < deadline:
            st, _, d = self.d.json("GET", "/v1/jobs/%s/partial?from=%d" % (job, nxt))
            self.assertEqual(st, 200, d)
            self.assertEqual((d["from"], d["next"] - nxt, d["truncated"]),
                             (nxt, len(d["items"]), False), d["next"])
            self.assertIn(d["status"], ("queued", "running"), "the sweep ended first")
            items += d["items"]
            nxt = d["next"]
            time.sleep(0.05)
        stage = self.d.status(job)
        self.d.request("DELETE", "/v1/jobs/" + job)
        watcher.join(120)
        self.assertEqual(stage["status"], "running")
        self.assertGreaterEqual(len(items), 4, "values listed while the sweep ran")
        # a follow sweep is one task: every value once, in order
        self.assertEqual([it["index"] for it in items], list(range(len(items))))
        ref = dict(spec, values=values[:len(items)])
        _, _, rd = self.d.submit(ref)
        self.assertEqual(self.d.wait_final(rd["id"], 120)["status"], "done")
        _, _, res = self.d.json("GET", "/v1/jobs/%s/result" % rd["id"])
        print("\n  follow sweep: %d values listed while it ran, equal to a job of them"
              % len(items))
        for it in items:
            k = it["index"]
            self.assertEqual(it["value"], values[k])
            self.assertEqual(it["points"], res["points"][k], "points of value %d" % k)
            self.assertEqual(it["period"], res["period"][k])
            self.assertEqual(it["winding"], res["winding"][k])
        # the events named the stage and the swept gamma, never going back
        self.assertTrue(out, "the event stream did not end")
        progress = [json.loads(d) for e, d, _ in out[0][2] if e == "progress"]
        sweep = [p for p in progress if p.get("stage") == "sweep"]
        self.assertGreater(len(sweep), 0, progress[:3])
        for a, b in zip(sweep, sweep[1:]):
            self.assertEqual(a["parameter"], "gamma")
            self.assertLessEqual(a["value"], b["value"], "gamma went back: %r" % sweep)
            self.assertLessEqual(a["progress"], b["progress"])
        self.assertTrue(all(p["value"] in values for p in sweep), sweep)
        # ended: no items; bad from: 400; unknown job: 404
        st, _, d = self.d.json("GET", "/v1/jobs/%s/partial" % rd["id"])
        self.assertEqual((st, d["status"], d["items"], d["next"]), (200, "done", [], 0))
        st, hdr, body = self.d.request("GET", "/v1/jobs/%s/partial?from=-1" % job)
        harness.check_problem(self, st, hdr, body, 400)
        self.assertEqual(json.loads(body).get("parameter"), "from")
        st, _, _ = self.d.json("GET", "/v1/jobs/%s/partial" % ("0" * 64))
        self.assertEqual(st, 404)

    def test_partial_values_of_a_fixed_lyapunov_sweep(self):
        spec = {"kind": "lyapunov", "transient_periods": 50, "periods": 100,
                "sweep": {"parameter": "gamma", "from": 2.5, "to": 3.1, "count": 16,
                          "mode": "fixed"}}
        _, _, doc = self.d.submit(spec)
        items, early, progress = self.poll_partial(doc["id"], every=0.05)
        _, _, res = self.d.json("GET", "/v1/jobs/%s/result" % doc["id"])
        print("\n  fixed lyapunov sweep: %d items, %d while running" % (len(items), early))
        idx = [it["index"] for it in items]
        self.assertEqual(len(idx), len(set(idx)), "a value listed twice")
        for it in items:
            k = it["index"]
            self.assertEqual(it["value"], res["values"][k])
            self.assertEqual(it["exponents"], res["exponents"][k], "value %d" % k)

    def test_two_watchers_of_one_job(self):
        spec = harness.long_spec(1500.0)
        _, _, doc = self.d.submit(spec)
        out = [None, None]

        def watch(i):
            out[i] = self.d.events(doc["id"], timeout=60)

        threads = [threading.Thread(target=watch, args=(i,)) for i in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(70)
        for r in out:
            self.assertIsNotNone(r)
            st, hdr, events, _ = r
            self.check_stream_headers(st, hdr)
            self.assertEqual(events[-1][0], "end")
            self.assertEqual(end_status(self, events[-1][1]), "done")

    def test_finished_job_status_and_end_at_once(self):
        spec = {"kind": "simulate", "t_end": 100.0}
        _, _, doc = self.d.submit(spec)
        self.assertEqual(self.d.wait_final(doc["id"], 30)["status"], "done")
        st, hdr, events, took = self.d.events(doc["id"], timeout=10)
        self.check_stream_headers(st, hdr)
        names = [e for e, _, _ in events]
        print("\n  finished job: events %r, closed after %.3f s" % (names, took))
        self.assertIn("status", names)
        self.assertEqual(names[-1], "end")
        status_docs = [json.loads(d) for e, d, _ in events if e == "status"]
        self.assertEqual(status_docs[-1]["status"], "done")
        self.assertEqual(end_status(self, events[-1][1]), "done")
        self.assertLess(took, 5.0, "the stream of a finished job did not close at once")

    def test_cancelled_job_stream_ends(self):
        spec = harness.long_spec(5000.0)
        _, _, doc = self.d.submit(spec)
        self.d.wait_running(doc["id"])
        res = []
        t = threading.Thread(target=lambda: res.append(self.d.events(doc["id"], timeout=30)))
        t.start()
        time.sleep(0.3)      # not a synchronisation: the stream may open before or after
        st, _, _ = self.d.request("DELETE", "/v1/jobs/" + doc["id"])
        self.assertIn(st, (200, 202, 204))
        t.join(40)
        self.assertTrue(res, "event stream did not end after the job was cancelled")
        st, hdr, events, _ = res[0]
        self.check_stream_headers(st, hdr)
        self.assertEqual(events[-1][0], "end")
        self.assertEqual(end_status(self, events[-1][1]), "cancelled")


class EventsLifecycle(unittest.TestCase):
    def test_queued_job_stream_and_many_watchers(self):
        d = harness.Daemon(self, workers=1).start()
        _, _, a = d.submit(harness.long_spec(5000.0))
        d.wait_running(a["id"])
        _, _, b = d.submit(harness.long_spec(5004.0))
        res = {}

        def watch(key, job):
            res[key] = d.events(job, timeout=40)

        threads = [threading.Thread(target=watch, args=(("a", i), a["id"])) for i in range(16)]
        threads.append(threading.Thread(target=watch, args=("b", b["id"])))
        for t in threads:
            t.start()
        # the daemon keeps answering while 17 streams are open
        st, _, doc = d.json("GET", "/healthz", timeout=10)
        self.assertEqual((st, doc), (200, {"status": "ok"}))
        self.assertEqual(d.status(b["id"])["status"], "queued")
        # a streamed queued job, cancelled: its stream ends with cancelled
        d.request("DELETE", "/v1/jobs/" + b["id"])
        d.request("DELETE", "/v1/jobs/" + a["id"])
        for t in threads:
            t.join(45)
        self.assertEqual(len(res), 17, "some streams did not end")
        for key, (st, hdr, events, _) in res.items():
            self.assertEqual(st, 200)
            self.assertTrue(events, key)
            self.assertEqual(events[-1][0], "end", key)
            self.assertEqual(end_status(self, events[-1][1]), "cancelled", key)
        first_b = [json.loads(dt) for e, dt, _ in res["b"][2] if e == "status"]
        self.assertTrue(first_b and first_b[0]["status"] == "queued",
                        "the stream of a queued job starts with its status")

    def test_sigterm_with_open_stream(self):
        # suspended SSE connections must not keep the daemon from stopping
        d = harness.Daemon(self, workers=1).start()
        _, _, a = d.submit(harness.long_spec(5000.0))
        d.wait_running(a["id"])
        res = []
        errors = []

        def watch():
            try:
                res.append(d.events(a["id"], timeout=30))
            except Exception as e:          # a reset stream is acceptable; a hang is not
                errors.append(e)

        threads = [threading.Thread(target=watch) for _ in range(3)]
        for t in threads:
            t.start()
        # wait until the streams are open: the first progress event reaches each (poll)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and d.status(a["id"])["progress"] < 0.05:
            time.sleep(0.02)
        t0 = time.monotonic()
        rc = d.stop(timeout=10)
        print("\n  SIGTERM with 3 open streams: exit %r after %.2f s" % (rc, time.monotonic() - t0))
        self.assertEqual(rc, 0)
        for t in threads:
            t.join(15)
            self.assertFalse(t.is_alive(), "an event stream stayed open after the daemon stopped")


if __name__ == "__main__":
    harness.main()
