"""`tturt replay` of the logs `tturt sil --log` writes: the real daemons over real udpm,
in lockstep (deterministic), replayed through tturt._node.ControllerNode."""
import json
import subprocess
import sys
import time

import numpy as np
import pytest

import tturt
from lcm_helpers import unique_url
from tturt import _node
from tturt.vehicle.lcmlog import read_log
from tturt.vehicle.replay import replay

pytestmark = pytest.mark.lcm

DURATION = 30.0
#: Noise on eta only: tturt-sim drew it otherwise than tturt.simulate before they shared
#: the core's NoiseSource, so this run was not simulate's.
ETA_NOISE = [0.003, 0.003, 0.003, 0.005, 0.005, 0.005]


@pytest.fixture(scope="module")
def lockstep(tmp_path_factory):
    from tturt.vehicle.sil import SilOptions, run_sil

    folder = tmp_path_factory.mktemp("replay")
    scenario = tturt.RunSpec(max_thrust=60.0, t_end=DURATION, tilt_duration=0.9, eta_noise_std=ETA_NOISE,
                             seed=5).save(folder / "s.yaml")
    log = folder / "run.lcm"
    start = time.monotonic()
    report = run_sil(SilOptions(scenario=str(scenario), duration=DURATION, lockstep=True, realtime=False,
                                setpoint_rate_limit=False, lcm_url=unique_url(), log=str(log)))
    return report, log, scenario, time.monotonic() - start


def test_the_lockstep_sil_with_noise_commands_what_tturt_simulate_does(lockstep):
    """One seed, the same noise: every command of the daemons is simulate's, to 1e-9.
    (The metrics differ by their definition: the SIL hears the measured states, simulate
    records the true ones; docs/logs.md.)"""
    report, path, scenario, wall = lockstep
    reference = tturt.simulate(scenario=scenario)
    log = read_log(path)
    own = log.own_commands() & (log.thrust_valid_us > 0)
    assert report["messages"]["TTURT_STATE"] == 3000 and report["states_in_run"] == 3000
    np.testing.assert_array_equal(log.thrust_utime[own], np.arange(3000) * 10_000)
    np.testing.assert_allclose(log.thrust[own], reference.thrust, rtol=0, atol=1e-9)
    assert report["switches"] == reference.switches
    noiseless = tturt.simulate(scenario=scenario, eta_noise_std=0.0)
    assert np.abs(noiseless.thrust - reference.thrust).max() > 1e-3  # the noise mattered
    assert wall < DURATION


def test_the_log_holds_the_whole_run_and_says_what_it_was(lockstep):
    report, path, _, _ = lockstep
    log = read_log(path)
    assert log.counts["TTURT_STATE"] == 3000 and log.undecodable == 0  # the logger listened from the start
    assert log.run_info["lockstep"] and log.run_info["duration"] == DURATION and log.run_info["start_utime"] == 0
    assert log.run_info["controller_config"] == report["controller_config"]


def test_the_logs_metrics_are_the_reports(lockstep):
    report, path, _, _ = lockstep
    log = read_log(path)
    got = log.metrics()
    for key in ("converged", "final_max_dimless", "mean_error_norm", "switches"):
        assert got[key] == report[key], key
    assert got["states"] == report["states_in_run"]
    assert log.as_result().metrics() == {k: got[k] for k in log.as_result().metrics()}


def test_a_replay_with_the_recorded_configuration_is_exact(lockstep):
    _, path, _, _ = lockstep
    start = time.perf_counter()
    result = replay(path)
    wall = time.perf_counter() - start
    summary = result.summary()
    assert summary["mode"] == "lockstep" and summary["controller_config"] == "recorded in the log"
    assert summary["ticks"] == 3000 and summary["notes"] == []
    assert summary["largest_difference"] == 0.0 and summary["same"], summary
    assert result.stop[-1]  # the stop command, compared too
    assert wall < 10.0  # far faster than the 30 s it replays (about 0.1 s here)


def test_replay_shows_what_another_configuration_would_have_commanded(lockstep, tmp_path):
    report, path, _, _ = lockstep
    config = _node.parse_controller_config(report["controller_config"])
    other = tmp_path / "slower_servo.yaml"
    other.write_text(report["controller_config"].replace("tilt_duration: 0.9", "tilt_duration: 1.5", 1))
    assert _node.load_controller_config(str(other)).tilt_duration == 1.5 != config.tilt_duration
    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "replay", str(path), "--controller-config", str(other)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3, proc.stderr
    summary = json.loads(proc.stdout)
    first = summary["first_difference"]
    # The same until the first tilt ends: the slower servo keeps the thrust off longer.
    tilting = replay(path).logged["tilting"]
    start = int(np.argmax(tilting))
    end = start + int(np.argmax(~tilting[start:]))
    assert end > start and first["tick"] == end, (start, end, first)
    assert first["logged"]["tilting"] is False and first["replayed"]["tilting"] is True
    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "replay", str(path)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0 and json.loads(proc.stdout)["largest_difference"] == 0.0, proc.stderr


def test_the_sil_report_reruns_in_simulate(lockstep):
    """--json records the scenario both daemons read: tturt.simulate of it is the run."""
    report, path, _, _ = lockstep
    again = tturt.RunSpec(scenario=report["spec"]).run()
    log = read_log(path)
    own = log.own_commands() & (log.thrust_valid_us > 0)
    np.testing.assert_allclose(log.thrust[own], again.thrust, rtol=0, atol=1e-9)
    assert report["spec"]["simulation"]["noise"]["seed"] == 5
    assert np.allclose(report["spec"]["simulation"]["noise"]["eta_std"], ETA_NOISE)
