"""`tturt view` on the command line: a run folder, bad sources, the missing extra, and
--live on a running lockstep SIL (its log is the truth the live recording is checked
against)."""
from __future__ import annotations

import subprocess
import sys

import pytest

from lcm_helpers import unique_url
from rrd_helpers import read_rrd as _read

pytestmark = pytest.mark.slow
rerun = pytest.importorskip("rerun", reason="the viewer extra: pip install '.[viewer]'")


def _tturt(*args, env_extra=None, tmp=None):
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "TTURT_DEBUG")}
    return subprocess.run([sys.executable, "-m", "tturt.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=120, cwd=tmp, env=env)


def test_tturt_view_saves_a_simulate_folder(tmp_path):
    proc = _tturt("simulate", "--tilt-duration", "1.5", "--t-end", "10", "--out", tmp_path / "run", "--plot", "")
    assert proc.returncode in (0, 3), proc.stderr
    proc = _tturt("view", tmp_path / "run", "--save", tmp_path / "run.rrd")
    assert proc.returncode == 0, proc.stderr
    assert "1000 ticks, 501 3D frames" in proc.stderr and (tmp_path / "run.rrd").stat().st_size > 1000


def _log_of_other_channels(folder):
    import lcm

    path = folder / "other.lcmlog"
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for k in range(5):
        log.write_event(1000 * k, "SOMETHING_ELSE", b"\x00" * 8)
    log.close()
    return path


@pytest.mark.parametrize("make, message", [
    (lambda d: d / "missing.yaml", "no such file"),
    (lambda d: d, "a folder without scenario.yaml"),
    (_log_of_other_channels, "without TTURT_STATE messages"),
])
def test_tturt_view_refuses_bad_sources_in_one_line(tmp_path, make, message):
    source = make(tmp_path)
    proc = _tturt("view", source, "--save", tmp_path / "x.rrd")
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.rrd").exists()


def test_tturt_view_without_the_extra_says_which_to_install(tmp_path):
    code = ("import sys; sys.modules['rerun'] = None\n"
            "from tturt.cli import main\nsys.exit(main(['view', 'x.yaml', '--save', 'x.rrd']))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert proc.returncode == 2 and "pip install 'tturt[viewer]'" in proc.stderr, proc.stderr


@pytest.mark.lcm
def test_the_live_view_records_what_a_running_sil_sends(tmp_path):
    """The viewer listens first; a lockstep SIL (6 s simulated, about a second of wall
    time) runs meanwhile; every pose and thrust the viewer recorded is one the SIL's log holds."""
    from tturt.vehicle.lcmlog import read_log

    url = unique_url()
    view = subprocess.Popen([sys.executable, "-m", "tturt.cli", "view", "--live", "--lcm-url", url, "--duration", "4",
                             "--save", str(tmp_path / "live.rrd")], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    assert "listening on" in view.stderr.readline()  # subscribed: nothing the SIL sends is missed
    sil = _tturt("sil", "--duration", "6", "--lockstep", "--lcm-url", url, "--log", tmp_path / "s.lcmlog", "--quiet")
    assert sil.returncode in (0, 3), sil.stderr
    _, err = view.communicate(timeout=60)
    assert view.returncode == 0, err
    log = read_log(tmp_path / "s.lcmlog")
    got = _read(tmp_path / "live.rrd")
    x = [v[0] for v in got["/pose/x"]["Scalars:scalars"]]
    assert len(x) >= 0.9 * len(log.state_t), (len(x), len(log.state_t))
    assert set(x) <= set(float(v) for v in log.eta[:, 0])
    f1 = {v[0] for v in got["/thrust/f1"]["Scalars:scalars"]}
    assert f1 <= {float(v) for v in log.thrust[:, 0]} and len(f1) > 10
    assert f"{len(x)} states" in err and "0 refused, 0 undecodable" in err


@pytest.mark.lcm
def test_tturt_sil_view_save_records_the_run_beside_it(tmp_path):
    from tturt.vehicle.lcmlog import read_log

    proc = _tturt("sil", "--lockstep", "--duration", "5", "--log", tmp_path / "s.lcmlog", "--view-save",
                  tmp_path / "v.rrd", "--quiet")
    assert proc.returncode in (0, 3), proc.stderr
    assert "tturt view --live:" in proc.stderr and "0 refused" in proc.stderr
    log = read_log(tmp_path / "s.lcmlog")
    x = [v[0] for v in _read(tmp_path / "v.rrd")["/pose/x"]["Scalars:scalars"]]
    assert len(x) == len(log.state_t) and x == [float(v) for v in log.eta[:, 0]]  # every state, in order
