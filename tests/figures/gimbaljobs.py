"""Shared helpers of the figure report: run gimbal job specs in parallel and read results.

Python 3 standard library only. Used by make_report.py (which writes the specs and the
report) and by check_report.py (which re-runs a few of the report's specs).
"""
import concurrent.futures
import json
import math
import os
import subprocess

ETA = 0.12
T = 2 * math.pi / ETA          # forcing period of the paper's parameters (tau units)
HERE = os.path.dirname(os.path.abspath(__file__))
SPEC_DIR = os.path.join(HERE, "specs")


def spec_text(spec):
    """The bytes a spec file holds (sorted keys, so that files diff cleanly)."""
    return json.dumps(spec, sort_keys=True, indent=1) + "\n"


class JobFailed(Exception):
    pass


class Runner:
    """Runs `gimbal run SPEC --workers 1` processes, `jobs` at a time.

    Each process runs one spec on one thread; results do not depend on the thread count
    (gimbal reduces its tasks in task order), so running two processes side by side uses
    both cores and changes no number. With db=None every run is --no-cache.
    """

    def __init__(self, gimbal, jobs=2, db=None, log=None):
        self.gimbal = os.path.abspath(gimbal)
        self.jobs = max(1, jobs)
        self.db = db
        self.log = log

    def _one(self, path):
        cmd = [self.gimbal, "run", path, "--workers", "1"]
        cmd += ["--db", self.db] if self.db else ["--no-cache"]
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        if proc.returncode != 0 or not proc.stdout.strip():
            try:
                # the problem document is the last line (progress lines come first)
                lines = proc.stderr.decode("utf-8", "replace").strip().splitlines()
                prob = json.loads(lines[-1] if lines else "")
            except ValueError:
                prob = {"detail": proc.stderr.decode("utf-8", "replace")[:500]}
            return {"_failed": True, "problem": prob, "returncode": proc.returncode}
        return json.loads(proc.stdout)

    def run_files(self, paths):
        """{path: result} for every spec file; a failed job gives {"_failed": True, ...}."""
        out = {}
        with concurrent.futures.ThreadPoolExecutor(self.jobs) as ex:
            futs = {ex.submit(self._one, p): p for p in paths}
            for f in concurrent.futures.as_completed(futs):
                out[futs[f]] = f.result()
                if self.log:
                    self.log(".")
        return out


def get_path(doc, path):
    """doc at a path like 'period[0]' or 'equilibria[1].forced_verdict'."""
    cur = doc
    for part in path.split("."):
        name, _, rest = part.partition("[")
        if name:
            cur = cur[name]
        while rest:
            idx, _, rest = rest.partition("]")
            cur = cur[int(idx)]
            rest = rest.lstrip("[")
    return cur


def wrap(b):
    """beta into (-pi, pi]."""
    w = math.remainder(b, 2 * math.pi)
    return math.pi if w == -math.pi else w


def winding_class(w, tol=0.02):
    """The nearest integer winding when within tol, else None (a diffusing winding)."""
    r = round(w)
    return int(r) if abs(w - r) < tol else None
