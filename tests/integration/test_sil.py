"""The two-process SIL over real udpm, as `tturt sil` runs it, and its LCM log."""
import json
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from lcm_helpers import SIL_DURATION, SIL_RUN, processes_on, unique_url, wait_gone
from tturt import msgs
from tturt.vehicle.lcmlog import read_log

pytestmark = pytest.mark.lcm




@pytest.fixture(scope="module")
def sil_run():
    """The suite's wall-clock SIL (lcm_helpers.SIL_RUN), started at collection: waited for here."""
    proc, folder = SIL_RUN.result()
    return proc, folder / "s.json", folder / "s.lcmlog", folder / "s.png"


def test_sil_converges_with_600_ms_tilting(sil_run):
    proc, report_path, _, _ = sil_run
    assert proc.returncode == 0, proc.stdout + proc.stderr
    report = json.loads(report_path.read_text())
    assert report["converged"] and report["final_max_dimless"] < 1.0
    assert report["switches"] >= 2                     # it really switched configurations
    assert report["exit_codes"] == {"tturt-controller": 0, "tturt-sim": 0, "lcm-logger": 0}
    assert report["final_thrust_zero"] and report["final_mode"] == msgs.controller_status_t.MODE_STOPPED
    assert report["final_mode_name"] == "STOPPED"
    # No garbage and no refused set point; a few states may be refused as not advancing
    # when tturt-sim catches up after a host stall on a loaded machine (its catch-up
    # stamps; a known fault of the sim, not of the controller): at most 1 %.
    assert report["rejected"]["packets"] == 0 and report["rejected"]["setpoints"] == 0
    assert report["rejected"]["states"] <= 0.01 * report["messages"]["TTURT_STATE"]
    # The loop's own timing: woken at its deadlines (p99 well inside the 10 ms period, not
    # zero: a real clock), a deadline missed at most now and then (host stalls).
    assert 0.0 < report["period_error_p99_us"] < 5000.0
    assert report["deadline_misses"] < 0.05 * report["controller_ticks"]
    counts = report["messages"]
    # 100 Hz states and thrust, 10 Hz status, over at least the run (loosely: shared cores),
    # the set point resent each second.
    assert counts["TTURT_STATE"] > 83 * SIL_DURATION and counts["TTURT_THRUST"] > 83 * SIL_DURATION
    assert 8.3 * SIL_DURATION < counts["TTURT_STATUS"] < 13 * SIL_DURATION
    assert counts["TTURT_SETPOINT"] >= SIL_DURATION - 1


def test_the_log_decodes_with_tturt_msgs(sil_run):
    proc, report_path, log_path, plot = sil_run
    assert proc.returncode == 0, proc.stdout + proc.stderr
    report = json.loads(report_path.read_text())
    log = read_log(log_path)
    assert log.undecodable == 0
    # The logger heard what the harness heard (within the start/stop edges).
    for channel in ("TTURT_STATE", "TTURT_THRUST", "TTURT_STATUS"):
        assert abs(log.counts[channel] - report["messages"][channel]) <= 0.02 * report["messages"][channel] + 5
    np.testing.assert_allclose(log.eta_d[-1], [0, 0, 0.3, 0, 0, 0], atol=1e-12)
    result = log.as_result()
    assert result.dimless[0].max() > 2.5 and result.dimless[-1].max() < 1.0  # from the start to the set point
    assert np.all(np.diff(log.state_t) >= 0)  # in order (a catch-up after an overrun may share a stamp)
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_the_logs_metrics_are_the_reports(sil_run):
    """One run, one answer: the report's final_max_dimless was 0.0598 and the log's
    0.0767 (read_log(...).as_result()), because the log's took every state the logger
    heard (before the set point, and 0.3 s of drifting after the controller stopped) on
    the logger's clock. Both are now tturt.run.metrics of the run's states: from the first
    set point for --duration, timed by their utime."""
    proc, report_path, log_path, _ = sil_run
    assert proc.returncode == 0, proc.stdout + proc.stderr
    report = json.loads(report_path.read_text())
    log = read_log(log_path)
    assert log.run_info["start_utime"] == report["start_utime"] and log.run_info["duration"] == SIL_DURATION
    got = log.metrics()
    result = log.as_result()
    for key in ("converged", "final_max_dimless", "mean_error_norm"):
        assert got[key] == report[key] == getattr(result, key), key
    assert got["switches"] == report["switches"] == result.switches
    assert got["steady_offset"] == report["steady_offset"] == result.metrics()["steady_offset"] is not None
    assert got["states"] == report["states_in_run"] == len(result.t)
    assert log.counts["TTURT_STATE"] > got["states"]  # the log holds states before and after the run


def test_a_fixed_rate_log_replays_to_its_commands(sil_run):
    """The controller ticked on its own clock: the replay ticks at the commands' utimes
    with the state each was computed from (the log does not say when each message reached
    the controller: a tick whose set point or state came within a few microseconds of it
    could differ, and a tick the logger lost shifts the tick count; see docs/logs.md)."""
    from tturt.vehicle.replay import replay

    proc, report_path, log_path, _ = sil_run
    assert proc.returncode == 0, proc.stdout + proc.stderr
    report = json.loads(report_path.read_text())
    summary = replay(log_path).summary()
    # Each logged command is one replayed tick: about the controller's own count (the
    # logger starts a moment later and may lose a few), never its 100 Hz nominal exactly
    # (a shared core delays the first tick: 2498 of a nominal 2500 failed a CI run).
    assert summary["mode"] == "fixed-rate"
    assert 0.95 * report["controller_ticks"] <= summary["ticks"] <= report["controller_ticks"]
    if summary["notes"]:  # messages lost by lcm-logger on a loaded host: the replay says so
        assert summary["differing_ticks"] < 0.05 * summary["ticks"], summary
    else:
        assert summary["same"] and summary["largest_difference"] <= 1e-9, summary


def test_log_plot_command(sil_run, tmp_path):
    _, _, log_path, _ = sil_run
    out = tmp_path / "log.png"
    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "log", "plot", str(log_path), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_log_plot_rejects_a_file_that_is_not_a_log(tmp_path):
    bogus = tmp_path / "not.lcmlog"
    bogus.write_bytes(b"this is not an LCM log at all" * 10)
    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "log", "plot", str(bogus)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "not.lcmlog" in proc.stderr and "Traceback" not in proc.stderr


def _start_sil(url, log, *extra):
    proc = subprocess.Popen([sys.executable, "-m", "tturt.cli", "sil", "--duration", "120", "--lcm-url", url,
                             "--log", str(log), "--quiet", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, stdin=subprocess.DEVNULL)
    end = time.monotonic() + 30.0
    while time.monotonic() < end and (not log.exists() or log.stat().st_size < 100000):
        time.sleep(0.1)  # running a second or two, and logging
    assert log.exists() and log.stat().st_size >= 100000, "the SIL did not get going"
    return proc


def test_a_terminated_sil_stops_everything_with_zero_thrust_last(tmp_path):
    url, log, report = unique_url(), tmp_path / "stopped.lcmlog", tmp_path / "stopped.json"
    proc = _start_sil(url, log, "--json", str(report))
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    # The run so far is reported, marked interrupted (no report was written before).
    partial = json.loads(report.read_text())
    assert partial["interrupted"] is True and partial["exit_codes"]["tturt-controller"] == 0
    assert partial["messages"]["TTURT_STATE"] > 100 and partial["final_thrust_zero"]
    assert wait_gone(url), "daemons left running"
    messages = read_log(log)
    assert len(messages.thrust_t) > 100
    assert np.all(messages.thrust[-1] == 0.0)  # the controller's last word
    assert messages.status[-1].mode == msgs.controller_status_t.MODE_STOPPED


def test_a_killed_sil_takes_its_daemons_with_it(tmp_path):
    url = unique_url()
    proc = _start_sil(url, tmp_path / "killed.lcmlog")
    assert len(processes_on(url)) >= 2
    proc.kill()  # SIGKILL: no Python clean-up runs at all
    proc.communicate(timeout=30)
    assert wait_gone(url), "daemons orphaned by a killed tturt sil"


def test_garbage_on_the_sils_channels_is_counted_not_fatal():
    import threading

    import lcm

    from tturt.vehicle.sil import SilOptions, run_sil

    url = unique_url()
    noise, done = lcm.LCM(url), threading.Event()

    def spray():
        while not done.wait(0.05):
            noise.publish("TTURT_STATE", b"not a state at all")

    thread = threading.Thread(target=spray, daemon=True)
    thread.start()
    try:
        report = run_sil(SilOptions(duration=5.0, lcm_url=url))
    finally:
        done.set()
        thread.join(5.0)
    assert report["undecodable"] > 10
    assert report["rejected"]["packets"] > 10  # the controller counted them too
    assert report["exit_codes"] == {"tturt-controller": 0, "tturt-sim": 0}
    assert report["final_thrust_zero"]
    assert wait_gone(url)


def test_sil_with_the_predictive_policy_converges_with_2_s_tilting():
    """`tturt sil --lockstep --switching-policy predictive --tilt-duration 2.0 --duration
    40`: the paper's rule fails from 1.5 s tilts, the predictive policy converges at 2 s,
    and its rollouts (about 1 ms each, one evaluation per tick) stay well inside the 10 ms
    period. Lockstep: the test is about the policy in the daemon, not the wall clock (the
    fixed-rate timing is test_daemons' and tools/benchmark_daemon.py's)."""
    from tturt.vehicle.sil import SilOptions, run_sil

    report = run_sil(SilOptions(duration=40.0, tilt_duration=2.0, switching_policy="predictive",
                                lcm_url=unique_url(), lockstep=True, realtime=False))
    assert report["switching_policy"] == "predictive"
    assert report["converged"] and report["final_max_dimless"] < 1.0, report
    assert report["switches"] >= 2
    assert report["exit_codes"] == {"tturt-controller": 0, "tturt-sim": 0}
    assert report["final_thrust_zero"]
    assert report["compute_p99_us"] < 10000.0  # well inside the 10 ms period (loosely: shared cores)


def test_sil_options_take_a_registry_policy_or_the_controllers_default():
    from tturt.vehicle.sil import SilOptions, default_switching_policy
    from tturt.model.names import SWITCHING_POLICIES

    assert default_switching_policy() == "predictive"  # tturt-controller's own default
    for name in SWITCHING_POLICIES:
        SilOptions(switching_policy=name).validate()
    with pytest.raises(ValueError, match="switching_policy 'mpc'"):
        SilOptions(switching_policy="mpc").validate()


# --- lockstep: the real daemons over real LCM, deterministic --------------------------

@pytest.mark.parametrize("overrides", [
    dict(tilt_duration=2.0, switching_policy="predictive"),
    dict(vehicle="tturt-long", tilt_duration=1.2, switching_policy="rate-gate", current=[0.05, 0, 0]),
    # Real water (lag, a varying current, a bottom-heavy CG, model error) with the presets'
    # observer. Without sensor noise: the report's metrics are of the states heard, which
    # carry the noise, where simulate's are of the true states.
    dict(water="realistic-varying", seed=5, preset="real-water", tilt_duration=0.6, eta_noise_std=0.0,
         nu_noise_std=0.0),
    dict(water="realistic", seed=6, preset="real-water-tilt-control", tilt_duration=1.5, eta_noise_std=0.0,
         nu_noise_std=0.0),
])
def test_a_lockstep_sil_is_tturt_simulate(tmp_path, overrides):
    """tturt-controller --lockstep ticks on each state, tturt-sim --lockstep waits for each
    command: the run is the one tturt.simulate makes, to 1e-9, whatever the machine's load."""
    import tturt
    from tturt.vehicle.sil import SilOptions, run_sil

    path = tturt.RunSpec(max_thrust=60.0, t_end=40.0, **overrides).save(tmp_path / "s.yaml")
    start = time.monotonic()
    report = run_sil(SilOptions(scenario=str(path), duration=40.0, lockstep=True, realtime=False,
                                setpoint_rate_limit=False, lcm_url=unique_url()))
    wall = time.monotonic() - start
    reference = tturt.simulate(scenario=path)
    assert report["messages"]["TTURT_STATE"] == 4000 and report["exit_codes"] == {"tturt-controller": 0,
                                                                                   "tturt-sim": 0}
    assert report["converged"] == reference.converged
    assert abs(report["mean_error_norm"] - reference.mean_error_norm) < 1e-9
    assert abs(report["final_max_dimless"] - reference.final_max_dimless) < 1e-9
    assert report["switches"] == reference.switches
    assert wall < 40.0  # faster than real time (about 2 s here)


def test_the_reports_spec_reruns_the_sil_run_in_simulate():
    """The paper's scenario in the SIL runs the daemon's own controller (predictive, 60 N,
    the SIL's duration): report["spec"] says so, and reruns the same run. It used to hold
    tturt-sim's file only (the paper's rule, ideal thrusters, 60 s): another run."""
    import tturt
    from tturt.vehicle.sil import SilOptions, run_sil

    report = run_sil(SilOptions(duration=30.0, lockstep=True, realtime=False, setpoint_rate_limit=False,
                                lcm_url=unique_url()))
    assert report["spec"]["controller"]["policy"]["name"] == report["switching_policy"] == "predictive"
    assert report["spec"]["controller"]["max_thrust"] == 60.0 and report["spec"]["simulation"]["t_end"] == 30.0
    assert report["setpoint_rate_limit"] is False
    rerun = tturt.RunSpec(scenario=report["spec"]).run()
    assert rerun.switches == report["switches"]
    assert abs(rerun.mean_error_norm - report["mean_error_norm"]) < 1e-9
    assert abs(rerun.final_max_dimless - report["final_max_dimless"]) < 1e-9


def test_tturt_sil_lockstep_on_the_command_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "sil", "--lockstep", "--duration", "20", "--quiet",
                           "--no-realtime", "--lcm-url", unique_url(), "--json", str(tmp_path / "r.json")],
                          capture_output=True, text=True, timeout=120)
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["lockstep"] and report["messages"]["TTURT_STATE"] == 2000, proc.stderr
    assert proc.returncode in (0, 3)


def test_the_real_daemons_right_the_vehicle_from_roll_180(tmp_path):
    """Before, states beyond 85 deg of roll were refused and nothing was ever commanded."""
    import math

    import tturt
    from tturt.vehicle.sil import SilOptions, run_sil

    path = tturt.RunSpec(eta0=[0.0, 0.0, 0.3, math.pi, 0.0, 0.0], eta_d=[0.0, 0.0, 0.3, 0.0, 0.0, 0.0],
                         max_thrust=60.0).save(tmp_path / "upside_down.yaml")
    report = run_sil(SilOptions(scenario=str(path), duration=40.0, lockstep=True, realtime=False, lcm_url=unique_url()))
    assert report["rejected"]["states"] == 0 and report["converged"], report


@pytest.mark.parametrize("options, message", [
    (dict(lcm_url="memq://"), "a udpm:// (or tcpq://) URL, got 'memq://'"),
    (dict(lcm_url="garbage"), "a udpm:// (or tcpq://) URL, got 'garbage'"),
    (dict(duration=1e12, lockstep=True), "duration: at most 100000 s"),
])
def test_sil_options_that_cannot_work_are_refused_before_any_process(options, message):
    from tturt.vehicle.sil import SilOptions, run_sil

    with pytest.raises(ValueError, match=re.escape(message)):
        run_sil(SilOptions(**options))


def test_tturt_sil_on_the_command_line_reruns_in_simulate_from_its_report(tmp_path):
    """`tturt sil --lockstep --no-setpoint-rate-limit --json R` then `tturt simulate
    --scenario` of R's spec: the same run."""
    import tturt

    out = tmp_path / "r.json"
    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "sil", "--lockstep", "--no-setpoint-rate-limit",
                           "--duration", "20", "--quiet", "--json", str(out)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode in (0, 3), proc.stderr
    report = json.loads(out.read_text())
    assert report["setpoint_rate_limit"] is False
    rerun = tturt.RunSpec(scenario=report["spec"]).run()
    assert rerun.switches == report["switches"] and abs(rerun.mean_error_norm - report["mean_error_norm"]) < 1e-9
    # The report itself is a scenario for every tool that takes one.
    simulate = subprocess.run([sys.executable, "-m", "tturt.cli", "simulate", "--scenario", str(out), "--plot", "",
                               "--json", str(tmp_path / "s.json")], capture_output=True, text=True, timeout=300)
    assert simulate.returncode in (0, 3), simulate.stderr
    again = json.loads((tmp_path / "s.json").read_text())
    assert again["switches"] == report["switches"]
    assert abs(again["mean_error_norm"] - report["mean_error_norm"]) < 1e-9
