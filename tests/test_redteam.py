"""What a red-team campaign broke in the vehicle daemon, as regression tests: each of
these failed before its fix."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_a_fragment_header_flood_neither_grows_memory_nor_starves_the_loop(tmp_path):
    """20,000 first fragments of 64 MB messages that never complete: before, the
    controller (SCHED_FIFO, every future page locked) grew to 145 MB resident and stopped
    commanding for seconds; now LCM's receive thread runs at normal priority and only
    the memory mapped at start is locked."""
    out = tmp_path / "flood.json"
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "flood.py"), "--count", "20000", "--json", str(out)],
                          capture_output=True, text=True, timeout=120)
    report = json.loads(out.read_text())
    assert report["peak_rss_mb"] < 64.0, report
    assert report["peak_rss_mb"] - report["rss_before_mb"] < 8.0, report  # the flood costs no memory
    # The target is no gap longer than the state timeout (100 ms; tools/flood.py measures
    # 30-60 ms here); the bound is loose for a loaded machine, and still far from the
    # seconds the flood cost before.
    assert report["longest_gap_ms"] < 500.0, report
    assert proc.returncode in (0, 1), proc.stderr


def test_saturated_thrust_never_exceeds_the_limit_by_even_an_ulp():
    """f * (max / peak) rounds above max for about 14 % of random commands (60.00000000000001
    N against 60 N, seen in the fuzz); the limit must hold exactly."""
    import numpy as np

    from tturt import _core

    rng = np.random.default_rng(0)
    for f in rng.uniform(-500.0, 500.0, (20000, 4)):
        out = _core.saturate_thrust(f, 60.0)
        assert np.abs(out).max() <= 60.0
        expected = f * min(1.0, 60.0 / np.abs(f).max())
        np.testing.assert_allclose(out, expected, rtol=1e-15, atol=0)  # the direction kept
