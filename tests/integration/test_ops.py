#!/usr/bin/env python3
"""
test_ops.py: the daemon as an operated service: JSON-lines logs and /metrics histograms.

- `--log-format json`: every stderr line is one JSON object with time, level and msg;
  each request completes with a "request" line whose request id is the response's
  X-Request-Id (distinct per request), with method, path, status and ms; the POST that
  created a job and the GETs of it carry its id as "job", and so do the worker's lines
  about it (running, done);
- /metrics: gimbal_job_run_seconds (histogram by kind) counts the finished job under its
  kind only, with cumulative buckets ending at +Inf = count and a sum within the job's
  own wall time (the status document's started_at .. finished_at: the metric runs from
  the job's publication after its claim to its end before the final store write);
  gimbal_job_queue_wait_seconds counts one wait per claimed job.

    python3 tests/integration/test_ops.py --gimbal build/release/gimbal
"""

import datetime
import json
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

STAB = {"kind": "stability", "model": {"gamma": 2.7},
        "chart": {"gamma": {"from": 0, "to": 3, "count": 3},
                  "eta": {"from": 0.12, "to": 0.24, "count": 2}}}


def t(s):
    return datetime.datetime.strptime(s, "%Y-%m-%dT%H:%M:%S.%fZ").timestamp()


class Ops(unittest.TestCase):
    def test_json_logs_and_histograms(self):
        d = harness.Daemon(self, workers=2, extra=["--log-format", "json"]).start()
        st, hdr, doc = d.json("POST", "/v1/jobs", STAB)
        self.assertEqual(st, 202)
        job = doc["id"]
        rid_post = hdr.get("x-request-id")
        self.assertRegex(rid_post or "", r"^[0-9a-f]{16}$")
        final = d.wait_final(job, 60)
        self.assertEqual(final["status"], "done")
        st, hdr, _ = d.request("GET", "/v1/jobs/%s" % job)
        rid_get = hdr.get("x-request-id")
        self.assertNotEqual(rid_get, rid_post)
        st, _, body = d.request("GET", "/metrics")
        self.assertEqual(st, 200)
        m = harness.parse_prometheus(body.decode())
        self.assertEqual(d.stop(), 0)

        lines = [json.loads(ln) for ln in d.stderr_text().splitlines() if ln.strip()]
        self.assertTrue(lines)
        for ln in lines:
            self.assertTrue({"time", "level", "msg"} <= set(ln), ln)
        reqs = {ln["request"]: ln for ln in lines if ln["msg"] == "request"}
        self.assertEqual(reqs[rid_post]["method"], "POST")
        self.assertEqual(reqs[rid_post]["path"], "/v1/jobs")
        self.assertEqual(reqs[rid_post]["status"], 202)
        self.assertEqual(reqs[rid_post]["job"], job)
        self.assertGreaterEqual(reqs[rid_post]["ms"], 0)
        self.assertEqual(reqs[rid_get]["job"], job)
        self.assertEqual(reqs[rid_get]["status"], 200)
        about = [ln["msg"] for ln in lines if ln.get("job") == job and ln["msg"] != "request"]
        self.assertTrue(any(s.startswith("running") for s in about), about)
        self.assertTrue(any(s.startswith("done") for s in about), about)

        name = "gimbal_job_run_seconds"
        self.assertEqual(harness.metric(m, name + "_count", kind="stability"), 1)
        self.assertEqual(harness.metric(m, name + "_count", kind="simulate"), 0)
        les = sorted((float(lab["le"]), v) for n, lab, v in m["samples"]
                     if n == name + "_bucket" and lab.get("kind") == "stability")
        self.assertEqual(les[-1], (float("inf"), 1))
        counts = [v for _, v in les]
        self.assertEqual(counts, sorted(counts), "buckets not cumulative")
        wall = t(final["finished_at"]) - t(final["started_at"])
        got = harness.metric(m, name + "_sum", kind="stability")
        self.assertGreater(got, 0)
        self.assertLessEqual(got, wall + 0.002)   # timestamps are rounded to 1 ms
        self.assertEqual(harness.metric(m, "gimbal_job_queue_wait_seconds_count"), 1)
        self.assertGreaterEqual(harness.metric(m, "gimbal_job_queue_wait_seconds_sum"), 0)


if __name__ == "__main__":
    harness.main()
