"""Work the suite starts at collection (tests/conftest.py), beside the whole session: a
wall-clock run whose real time would otherwise add to the suite's, or a batch of
processes run at low priority in the CPU the other tests leave idle. The fixture that
needs it waits for its result (and starts it itself when its tests run alone)."""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path

#: fixture name -> its BackgroundRun, registered when the test module is imported
RUNS: dict[str, "BackgroundRun"] = {}


class BackgroundRun:
    def __init__(self, work, lcm: bool = False, nice: int = 0):
        self.work = work  #: (run, folder) -> the result; its processes through run.process
        self.lcm, self.nice = lcm, nice  #: lcm: needs multicast (not started without it)
        self.folder: Path | None = None
        self.thread: threading.Thread | None = None
        self.outcome: tuple | None = None
        self.processes: list[subprocess.Popen] = []

    def start(self) -> None:
        if self.thread is None:
            self.folder = Path(tempfile.mkdtemp(prefix="tturt-test-background-"))
            self.thread = threading.Thread(target=self._run, daemon=True)
            self.thread.start()

    def _run(self) -> None:
        try:
            self.outcome = (True, self.work(self, self.folder))
        except BaseException as exc:  # handed to the test that waits for it
            self.outcome = (False, exc)

    def process(self, argv, timeout: float, **kwargs) -> subprocess.CompletedProcess:
        """argv run to its end (at this run's niceness), its output captured as text."""
        nice = self.nice
        popen = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                                 text=True, preexec_fn=(lambda: os.nice(nice)) if nice else None, **kwargs)
        self.processes.append(popen)
        out, err = popen.communicate(timeout=timeout)
        return subprocess.CompletedProcess(argv, popen.returncode, out, err)

    def result(self, timeout: float = 300.0):
        self.start()
        self.thread.join(timeout)
        if self.outcome is None:
            raise TimeoutError(f"the background run did not end within {timeout:g} s")
        ok, value = self.outcome
        if not ok:
            raise value
        return value

    def stop(self) -> None:
        for popen in self.processes:
            if popen.poll() is None:
                popen.terminate()  # tturt sil stops its daemons on SIGTERM
                try:
                    popen.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    popen.kill()
        if self.thread is not None:
            self.thread.join(30)
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)


def register(fixture: str, work, lcm: bool = False, nice: int = 0) -> BackgroundRun:
    RUNS[fixture] = run = BackgroundRun(work, lcm, nice)
    return run
