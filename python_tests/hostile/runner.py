"""Runs probe groups (probe.py) and fuzz shards (fuzz.py) in subprocesses, several at once."""
import json
import os
import pathlib
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

HERE = pathlib.Path(__file__).resolve().parent
PYTHON = sys.executable


class Run:
    def __init__(self, label, cmd, timeout):
        self.label, self.cmd, self.timeout = label, cmd, timeout
        self.returncode = None
        self.timed_out = False
        self.stdout = self.stderr = ""
        self.seconds = 0.0
        self.records = []

    def go(self):
        t0 = time.perf_counter()
        try:
            p = subprocess.run(self.cmd, capture_output=True, text=True, timeout=self.timeout,
                               env={**os.environ, "PYTHONFAULTHANDLER": "1"})
            self.returncode, self.stdout, self.stderr = p.returncode, p.stdout, p.stderr
        except subprocess.TimeoutExpired as e:
            self.timed_out = True
            self.stdout = (e.stdout or b"").decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
            self.stderr = (e.stderr or b"").decode() if isinstance(e.stderr, bytes) else (e.stderr or "")
        self.seconds = time.perf_counter() - t0
        for line in self.stdout.splitlines():
            line = line.strip()
            if line.startswith("{"):
                try:
                    self.records.append(json.loads(line))
                except json.JSONDecodeError:
                    pass
        return self

    def unfinished(self):
        """The probe that was running when the process died or hung (START without END)."""
        started = None
        for line in self.stderr.splitlines():
            if line.startswith("START "):
                started = line[6:].strip()
            elif line.startswith("END "):
                started = None
        return started

    def describe(self):
        how = f"timed out after {self.timeout} s (hang)" if self.timed_out else f"exited with {self.returncode}"
        if self.returncode is not None and self.returncode < 0:
            how += f" (signal {-self.returncode})"
        tail = "\n".join(self.stderr.splitlines()[-25:])
        return f"subprocess {self.label} {how}; running probe: {self.unfinished()}\n--- stderr tail ---\n{tail}"


def run_all(runs, workers=None):
    workers = workers or max(2, min(4, (os.cpu_count() or 2) + 1))
    with ThreadPoolExecutor(workers) as pool:
        return list(pool.map(Run.go, runs))
