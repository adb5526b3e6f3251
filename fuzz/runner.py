"""The supervisor of the fuzz campaign: runs cases in worker processes it watches, and summarises the outcomes.

Each worker (:mod:`fuzz.worker`) reads one case at a time. The parent polls it every 20 ms: a case that takes
more than ``timeout_s`` is killed and recorded as ``hang``, a worker whose resident memory (``VmRSS`` of
``/proc/<pid>/status``) exceeds ``rss_limit_mb`` as ``memory``, a worker that dies (a signal, an abort) as
``crash``; the worker is then restarted and the campaign goes on. An address-space limit of four times the RSS
limit is set in the worker as a backstop (numpy, scipy, pyarrow, ezc3d and pyxdf import under it; measured VmPeak
after the imports: about 0.5 GB).
"""

from __future__ import annotations

import json
import os
import queue
import select
import subprocess
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fuzz.mutations import Case

__all__ = ["FAILURES", "OUTCOMES", "Limits", "Supervisor", "summarise", "write_case"]

ROOT = Path(__file__).resolve().parent.parent
OUTCOMES = ("refused", "read-identical", "read-different", "read-quirk", "raw-error", "crash", "hang", "memory")
FAILURES = ("raw-error", "crash", "hang", "memory")


@dataclass(frozen=True)
class Limits:
    """Per-case limits: wall time (s) and the worker's resident memory (MB)."""

    timeout_s: float = 10.0
    rss_limit_mb: float = 1024.0
    recycle_mb: float = 600.0  # a worker left above this after a case is restarted: each case starts clean


def write_case(case: Case, folder: Path) -> Path:
    """Write the files of ``case`` under ``folder``; returns ``folder``."""
    for rel, data in case.files.items():
        p = folder / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        if rel == case.main and case.special == "fifo":
            os.mkfifo(p)
        elif rel == case.main and case.special == "zero":
            p.symlink_to("/dev/zero")
        else:
            p.write_bytes(data)
    return folder


def _rss_mb(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


class _Worker:
    def __init__(self, plugins: list[str], limits: Limits, log: Path) -> None:
        self.plugins, self.limits, self.log_path = plugins, limits, log
        self.proc: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
        env["INERTIA_FUZZ_AS_BYTES"] = str(int(4 * self.limits.rss_limit_mb * 2**20))
        self.log = open(self.log_path, "ab")
        self.proc = subprocess.Popen([sys.executable, "-m", "fuzz.worker", *self.plugins], cwd=ROOT, env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.log)
        ready = self._reply(60.0, count=False)
        if "ready" not in ready:
            raise RuntimeError(f"fuzz worker did not start: {ready} (log: {self.log_path})")

    def stop(self) -> None:
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.wait()
            self.log.close()
            self.proc = None

    def _stderr_tail(self) -> str:
        self.log.flush()
        lines = self.log_path.read_bytes().decode(errors="replace").splitlines()
        return " | ".join(ln for ln in lines[-4:] if not ln.startswith("fuzz worker:"))[:400]

    def _reply(self, timeout: float, *, count: bool = True) -> dict[str, Any]:
        assert self.proc is not None and self.proc.stdout is not None
        t0, peak = time.monotonic(), 0.0
        fd = self.proc.stdout
        while True:
            ready, _, _ = select.select([fd], [], [], 0.02)
            if ready:
                line = fd.readline()
                if line:
                    out = json.loads(line)
                    out["peak_rss_mb"] = round(max(peak, _rss_mb(self.proc.pid)), 1)
                    return out
            rss = _rss_mb(self.proc.pid)
            peak = max(peak, rss)
            code = self.proc.poll()
            if code is not None or (ready and not line):
                self.proc.wait()
                return {"outcome": "crash", "exception": f"worker exit {self.proc.returncode}",
                        "message": self._stderr_tail(), "seconds": round(time.monotonic() - t0, 3)}
            if count and rss > self.limits.rss_limit_mb:
                self.proc.kill()
                return {"outcome": "memory", "exception": f"RSS {rss:.0f} MB > {self.limits.rss_limit_mb:.0f} MB",
                        "message": "", "seconds": round(time.monotonic() - t0, 3), "peak_rss_mb": round(rss, 1)}
            if time.monotonic() - t0 > timeout:
                self.proc.kill()
                return {"outcome": "hang", "exception": f"no answer in {timeout:g} s", "message": "",
                        "seconds": round(time.monotonic() - t0, 3), "peak_rss_mb": round(peak, 1)}

    def run(self, request: dict[str, Any]) -> dict[str, Any]:
        if self.proc is None or self.proc.poll() is not None:
            self.stop()
            self.start()
        assert self.proc is not None and self.proc.stdin is not None
        try:
            self.proc.stdin.write((json.dumps(request) + "\n").encode())
            self.proc.stdin.flush()
        except BrokenPipeError:
            pass  # the worker died: _reply reports the crash
        rec = self._reply(self.limits.timeout_s)
        if rec["outcome"] in ("crash", "hang", "memory") or _rss_mb(self.proc.pid) > self.limits.recycle_mb:
            self.stop()
        return rec


class Supervisor:
    """Run cases in ``jobs`` supervised workers.

    Parameters
    ----------
    workdir : folder for the case files and the workers' logs.
    limits : per-case time and memory limits.
    jobs : number of workers run at once.
    plugins : modules whose ``FUZZ_FORMATS`` the workers add (see :mod:`fuzz.worker`).
    progress : called with ``(done, total)`` after each case.
    """

    def __init__(self, workdir: Path, limits: Limits | None = None, *, jobs: int = 1, plugins: Iterable[str] = (),
                 progress: Callable[[int, int], None] | None = None) -> None:
        self.workdir, self.limits, self.jobs = Path(workdir), limits or Limits(), max(1, jobs)
        self.plugins, self.progress = list(plugins), progress

    def run(self, cases: list[Case], seeds: dict[str, Case]) -> list[dict[str, Any]]:
        """Run every case (``seeds``: the seed case of each format, compared with); one record per case, in order."""
        known = self._seed_reads(seeds)
        todo: queue.Queue[tuple[int, Case]] = queue.Queue()
        for item in enumerate(cases):
            todo.put(item)
        records: list[dict[str, Any] | None] = [None] * len(cases)
        done = [0]
        lock = threading.Lock()

        def serve(k: int) -> None:
            worker = _Worker(self.plugins, self.limits, self.workdir / f"worker{k}.log")
            try:
                while True:
                    try:
                        i, case = todo.get_nowait()
                    except queue.Empty:
                        return
                    folder = write_case(case, self.workdir / case.format / f"{i:04d}")
                    rec = worker.run({"id": case.id, "format": case.format, "dir": str(folder), "main": case.main,
                                      "seed": known.get(case.format)})
                    rec.pop("digest", None)
                    rec.pop("all_quirks", None)
                    records[i] = {"id": case.id, "format": case.format, "mutation": case.mutation,
                                  "preserving": case.preserving, "nonfinite": case.nonfinite, "invalid": case.invalid,
                                  **rec}
                    with lock:
                        done[0] += 1
                        if self.progress:
                            self.progress(done[0], len(cases))
            finally:
                worker.stop()

        threads = [threading.Thread(target=serve, args=(k,), daemon=True) for k in range(self.jobs)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        return [r for r in records if r is not None]

    def _seed_reads(self, seeds: dict[str, Case]) -> dict[str, tuple[str, list[str]] | None]:
        """What each format's seed reads as (digest, quirks), read first in a worker of its own; None for a seed
        that does not read (its cases then count as read-different, and the seed case shows why)."""
        worker = _Worker(self.plugins, self.limits, self.workdir / "seeds.log")
        known: dict[str, tuple[str, list[str]] | None] = {}
        try:
            for fmt, case in seeds.items():
                folder = write_case(case, self.workdir / fmt / "seed")
                rec = worker.run({"id": case.id, "format": fmt, "dir": str(folder), "main": case.main, "seed": None})
                known[fmt] = (rec["digest"], rec["all_quirks"]) if "digest" in rec else None
        finally:
            worker.stop()
        return known


def _suspect(r: dict[str, Any]) -> str | None:
    """Why an outcome that is not a failure still looks wrong, or None."""
    o = r["outcome"]
    if o == "refused" and not r.get("names_file"):
        return "refusal does not name the file"
    if o == "refused" and "allow_pickle" in r.get("message", ""):
        return "numpy's allow_pickle hint reaches the user"
    if r["preserving"] and o not in ("read-identical", "read-quirk"):
        return "a change that keeps the data was not read as the seed"
    if r.get("invalid") and o.startswith("read"):
        return "input the format forbids was read"
    if r["nonfinite"] and o in ("read-identical", "read-different"):
        return "non-finite or implausible value read without a quirk note"
    if r.get("raw_warnings"):
        return "a raw Python warning reached the caller"
    return None


def summarise(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Per format: cases tried, count per outcome, refusals naming the file and "no reader recognises" refusals;
    the failing cases (raw-error, crash, hang, memory) and the suspect ones."""
    formats: dict[str, Any] = {}
    for r in records:
        f = formats.setdefault(r["format"], {"tried": 0, "outcomes": Counter(), "refused_naming_file": 0,
                                             "refused_unrecognised": 0, "suspect": 0})
        f["tried"] += 1
        f["outcomes"][r["outcome"]] += 1
        f["refused_naming_file"] += bool(r.get("names_file"))
        f["refused_unrecognised"] += bool(r.get("unrecognised"))
        why = _suspect(r)
        if why:
            r["suspect"] = why
            f["suspect"] += 1
    for f in formats.values():
        f["outcomes"] = {o: f["outcomes"].get(o, 0) for o in OUTCOMES}
    failing = [r for r in records if r["outcome"] in FAILURES]
    suspects = [r for r in records if r.get("suspect") and r["outcome"] not in FAILURES]
    return {"formats": formats, "failures": failing, "suspects": suspects,
            "totals": {o: sum(f["outcomes"][o] for f in formats.values()) for o in OUTCOMES}}
