"""Ctrl-C in a command: one line on stderr, exit 130, and what was finished kept (a
lockstep SIL's report marked interrupted); nothing half-made left behind (an empty --out
folder). Ctrl-C printed a 26-line traceback, and a sweep left its empty folder."""
import json
import signal
import subprocess
import sys
import time

import pytest

from lcm_helpers import unique_url, wait_gone

pytestmark = pytest.mark.slow


def interrupted(argv, ready, sig=signal.SIGINT, timeout=60):
    """Starts `tturt ARGV`, waits until ready() (polled), sends sig; (exit code, stderr)."""
    proc = subprocess.Popen([sys.executable, "-m", "tturt.cli", *map(str, argv)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    try:
        end = time.monotonic() + 30
        while not ready() and time.monotonic() < end and proc.poll() is None:
            time.sleep(0.05)
        assert proc.poll() is None, "it finished before the signal: make the work longer"
        proc.send_signal(sig)
        _, stderr = proc.communicate(timeout=timeout)
    finally:
        proc.kill()
    return proc.returncode, stderr


def test_ctrl_c_in_a_sweep_is_one_line_and_leaves_no_empty_folder(tmp_path):
    out = tmp_path / "never"
    start = time.monotonic()
    code, stderr = interrupted(["sweep", "--durations", *[f"{0.3 + 0.05 * k:.2f}" for k in range(60)],
                                "--t-end", "300", "--out", out, "--workers", "1"],
                               ready=lambda: time.monotonic() - start > 1.5)
    lines = [line for line in stderr.splitlines() if line.strip() and "sweep (" not in line]  # not the bar
    assert code == 130 and lines == ["tturt sweep: interrupted"], stderr
    assert not out.exists()


def test_ctrl_c_in_simulate_is_one_line(tmp_path):
    start = time.monotonic()
    code, stderr = interrupted(["simulate", "--t-end", "20000", "--plot", "", "--record-every", "100"],
                               ready=lambda: time.monotonic() - start > 1.5)
    assert code == 130 and stderr.strip().splitlines()[-1] == "tturt simulate: interrupted", stderr
    assert "Traceback" not in stderr


@pytest.mark.lcm
def test_an_interrupted_lockstep_sil_writes_its_report_so_far(tmp_path, sig=signal.SIGINT):
    # (SIGTERM takes the same path: test_sil.py's clock-paced run is stopped by it)
    url, log, report = unique_url(), tmp_path / "l.lcmlog", tmp_path / "l.json"
    code, stderr = interrupted(["sil", "--lockstep", "--duration", "3000", "--lcm-url", url, "--log", log,
                                "--json", report, "--quiet"],
                               ready=lambda: log.exists() and log.stat().st_size > 300_000, sig=sig)
    assert code == 130 and "Traceback" not in stderr, stderr
    partial = json.loads(report.read_text())
    assert partial["interrupted"] is True and partial["lockstep"] is True
    assert partial["messages"]["TTURT_STATE"] > 100
    assert wait_gone(url), "daemons left running"
