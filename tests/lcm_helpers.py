"""Helpers for tests that run the real executables over real LCM (udpm on this host)."""
from __future__ import annotations

import itertools
import os
import select
import signal
import subprocess
import time

from tturt.vehicle.daemons import LcmBus, executable

import background

#: Each pytest-xdist worker draws from a range of its own (consecutive workers' pids would
#: give overlapping ranges), offset by the pid so that two suites on one host rarely meet.
_WORKER = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw") or 0)
_ports = itertools.count(20000 + 6000 * (_WORKER % 7) + (os.getpid() % 600) * 8)


def unique_url() -> str:
    """A multicast port of its own per test, so runs never hear each other."""
    return f"udpm://239.255.76.67:{next(_ports)}?ttl=0"


class Bus:
    """An LCM instance recording (receive time, decoded message) per listened channel.
    Through tturt.vehicle.daemons.LcmBus (LCM's C++ API): no datagram can crash a test."""

    def __init__(self, url: str):
        self.lc = LcmBus(url)
        self.received: dict[str, list] = {}
        self._decoders = {}
        self._subs = []

    def listen(self, channel: str, decoder) -> None:
        self._decoders[channel] = decoder
        self.received.setdefault(channel, [])
        self._subs.append(self.lc.subscribe(channel, self._on_message))

    def _on_message(self, channel, data):
        self.received[channel].append((time.monotonic(), self._decoders[channel].decode(data)))

    def pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while (remaining := end - time.monotonic()) > 0:
            ready, _, _ = select.select([self.lc.fileno()], [], [], remaining)
            if ready:
                self.lc.handle_timeout(0)

    def wait_for(self, predicate, timeout: float, step: float = 0.02) -> bool:
        """Pumps until predicate() holds; False after `timeout` seconds (bounded)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.pump(step)
        return predicate()

    def publish(self, channel: str, msg) -> None:
        self.lc.publish(channel, msg.encode() if hasattr(msg, "encode") else msg)


def start(name: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen([str(executable(name)), *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, text=True, start_new_session=True)


def stop(process: subprocess.Popen, sig=signal.SIGTERM, timeout: float = 10.0) -> tuple[int, str]:
    if process.poll() is None:
        process.send_signal(sig)
    try:
        output, _ = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        output, _ = process.communicate()
        raise AssertionError(f"process did not stop within {timeout} s of signal {sig}:\n{output}")
    return process.returncode, output


def processes_on(url: str) -> list[int]:
    """PIDs of the daemons (not the Python harness) started with this LCM URL."""
    from pathlib import Path

    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                argv = (entry / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue  # gone meanwhile
            if any(url.encode() in arg for arg in argv) and b"tturt.cli" not in b" ".join(argv) \
                    and not argv[0].endswith(b"sh"):
                pids.append(int(entry.name))
    return pids


def wait_gone(url: str, timeout: float = 15.0) -> bool:
    """Bounded wait until no daemon started with `url` is left."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if not processes_on(url):
            return True
        time.sleep(0.1)
    return not processes_on(url)



#: s of the fixed-rate SIL run test_sil.py's tests share (the predictive policy is inside
#: the band from about 12 s on; converged takes the last 10 s).
SIL_DURATION = 25.0


def _sil_600ms(run, folder):
    """The one wall-clock SIL of the suite (25 s at 0.6 s tilts): (CompletedProcess, folder)."""
    import sys

    return run.process([sys.executable, "-m", "tturt.cli", "sil", "--duration", repr(SIL_DURATION), "--tilt-duration",
                        "0.6", "--lcm-url", unique_url(), "--json", str(folder / "s.json"), "--log",
                        str(folder / "s.lcmlog"), "--plot", str(folder / "s.png"), "--quiet"], timeout=180), folder


#: Fixture `sil_run` (test_sil.py) waits for it; the suite starts it at collection.
SIL_RUN = background.register("sil_run", _sil_600ms, lcm=True)
