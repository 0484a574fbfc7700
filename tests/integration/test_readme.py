#!/usr/bin/env python3
"""
test_readme.py: every example of README.md runs as printed.

The README is read as a user reads it:
- each indented block whose first line starts with `curl` is run by bash as printed, the
  service's address http://127.0.0.1:8080 replaced by the test daemon's and the word ID by
  the id of the job the block before submitted; a POST must answer 200 or 202, except the
  one the text introduces as bad input, which must answer its 422 problem with a pointer;
- each inline spec (`{"kind": ...}` between backticks, or a complete spec in an indented
  block) is POSTed as printed and must be accepted (200 or 202) and not fail: the jobs run
  on the daemon's workers for up to WAIT s each; one still running then is cancelled
  (a paper-size diagram is a minute of CPU) and counted as running, not as checked done;
- each `gimbal run`, `gimbal fields` and `gimbal bench ... --help`-free command of the
  README is run with the test's build where it does not start a long benchmark.

    python3 tests/integration/test_readme.py --gimbal build/release/gimbal
"""

import json
import os
import re
import subprocess
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
README = os.path.join(ROOT, "README.md")
WAIT = 20.0


def blocks(text):
    """The indented code blocks (4 spaces after a blank line) with their line numbers."""
    out, cur, start, prev_blank = [], [], 0, True
    for n, line in enumerate(text.split("\n"), 1):
        if line.startswith("    ") and (cur or prev_blank):
            if not cur:
                start = n
            cur.append(line[4:])
        else:
            if cur:
                out.append((start, "\n".join(cur)))
                cur = []
        prev_blank = line.strip() == ""
    if cur:
        out.append((start, "\n".join(cur)))
    return out


def inline_specs(text):
    """Every `...` span (possibly over lines) that parses as a JSON object with a kind."""
    out = []
    for m in re.finditer(r"`(\{[^`]*\})`", text):
        raw = m.group(1)
        try:
            doc = json.loads(raw)
        except ValueError:
            continue
        if isinstance(doc, dict) and "kind" in doc:
            out.append((text[:m.start()].count("\n") + 1, raw))
    return out


class Readme(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(README) as f:
            cls.text = f.read()

    def setUp(self):
        self.d = harness.Daemon(self, workers=2).start()
        self.base = "http://%s:%d" % (self.d.host, self.d.port)

    def test_curl_blocks(self):
        last_id = None
        ran = 0
        for line, block in blocks(self.text):
            if not block.lstrip().startswith("curl"):
                continue
            before = self.text[:self.text.find(block.split("\n")[0])]
            bad = "Bad input" in before[-400:]
            # one command per line, but a command may go on (open quote) over lines
            cmds, cur = [], ""
            for ln in block.split("\n"):
                cur = cur + "\n" + ln if cur else ln
                if cur.count("'") % 2 == 0:
                    cmds.append(re.sub(r"\s+#.*$", "", cur) if "'" not in cur.split("#")[-1] else cur)
                    cur = ""
            for cmd in cmds:
                c = cmd.replace("http://127.0.0.1:8080", self.base)
                if "ID" in c:
                    self.assertIsNotNone(last_id, "README line %d: ID before any job" % line)
                    c = c.replace("ID", last_id)
                c = re.sub(r"^curl ", "curl -w '\\n%{http_code}' ", c)
                if "/events" in c:
                    c = "timeout 20 " + c
                p = subprocess.run(["bash", "-c", c], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                   timeout=40)
                out = p.stdout.decode()
                body, _, code = out.rstrip("\n").rpartition("\n")
                code = int(code) if code.isdigit() else 0
                ran += 1
                if bad:
                    self.assertEqual(code, 422, "README line %d: %s -> %s %s" % (line, cmd, code, body))
                    self.assertIn('"pointer"', body)
                    continue
                if "-X DELETE" in c and code == 409:
                    # the job of the block before has ended already: the documented answer
                    self.assertIn("wrong-state", body)
                    continue
                self.assertIn(code, (200, 202), "README line %d: %s -> %s %s" % (line, cmd, code, body))
                if "-X POST" in c:
                    last_id = json.loads(body)["id"]
                    self.d.wait_final(last_id, 60)
        print("\n  %d curl commands run as printed" % ran)
        self.assertGreaterEqual(ran, 7)

    def test_inline_specs(self):
        specs = inline_specs(self.text)
        for line, block in blocks(self.text):
            b = block.strip()
            if b.startswith("{") and '"kind"' in b:
                try:
                    json.loads(b)
                    specs.append((line, b))
                except ValueError:
                    pass
        self.assertGreaterEqual(len(specs), 6, specs)
        jobs = []
        for line, raw in specs:
            st, _, body = self.d.request("POST", "/v1/jobs", raw.encode(),
                                         {"Content-Type": "application/json"})
            self.assertIn(st, (200, 202), "README line %d: %s -> %d %s" % (line, raw, st, body[:400]))
            jobs.append((line, raw, json.loads(body)["id"]))
        done = running = 0
        for line, raw, job in jobs:
            t0 = time.time()
            while True:
                s = self.d.status(job)
                if s["status"] in ("done", "failed", "cancelled") or time.time() - t0 > WAIT:
                    break
                time.sleep(0.2)
            self.assertNotIn(s["status"], ("failed",), "README line %d: %s failed: %s" % (line, raw, s.get("error")))
            if s["status"] == "done":
                done += 1
            else:
                running += 1
                self.d.request("DELETE", "/v1/jobs/" + job)
        print("\n  %d inline specs accepted: %d done, %d still running after %.0f s (cancelled)"
              % (len(jobs), done, running, WAIT))

    def test_gimbal_commands(self):
        ran = 0
        for line, block in blocks(self.text):
            for cmd in block.split("\n"):
                cmd = re.sub(r"\s+#.*$", "", cmd).strip()
                if not cmd.startswith("build/release/gimbal "):
                    continue
                args = cmd.split()[1:]
                if args[0] == "bench" or ">" in args:
                    continue        # minutes of benchmark; a redirection to a file
                p = harness.run_cli(args, timeout=60)
                self.assertEqual(p.returncode, 0, "README line %d: %s: %s" % (line, cmd, p.stderr[-300:]))
                ran += 1
        print("\n  %d gimbal commands run" % ran)
        self.assertGreaterEqual(ran, 2)


if __name__ == "__main__":
    harness.main()
