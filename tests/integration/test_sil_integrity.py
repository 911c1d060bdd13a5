"""A lockstep SIL cannot be fooled: tturt-sim takes only the answer of its paired
controller to the state it published, tturt-controller only states later than the last,
and any foreign message ends the run with exit 1 naming the channel and the count. The
result is the quiet run's, bit for bit (test_sil.py), or a clear failure: never another
result. Each attack here gave exit 0 and a wrong "converged" before (red-team campaign)."""
import threading

import numpy as np
import pytest

from lcm_helpers import unique_url
from tturt import _node, msgs
from tturt.vehicle.daemons import LcmBus
from tturt.vehicle.sil import SilError, SilOptions, run_sil

pytestmark = pytest.mark.lcm


def forged_command(utime: int, state_utime: int, source: int = 12345, thrust: float = 60.0) -> bytes:
    m = msgs.thrust_command_t()
    m.utime, m.state_utime, m.thrust, m.alpha_command = utime, state_utime, [thrust] * 4, 0.0
    m.valid_us, m.source = 1_000_000, source
    return m.encode()


def forged_state(utime: int) -> bytes:
    return _node.encode_vehicle_state(utime, np.array([1.0, 0, 0.5, 0, 0, 0]), np.zeros(6), 0.0)


def attack_during(url: str, on_state, stop: threading.Event) -> threading.Thread:
    """Calls on_state(bus, state) for each state heard on the SIL's bus until stop."""
    bus = LcmBus(url)

    def heard(channel, data):
        on_state(bus, msgs.vehicle_state_t.decode(data))

    bus.subscribe("TTURT_STATE", heard)

    def listen():
        while not stop.is_set():
            bus.handle_timeout(20)

    thread = threading.Thread(target=listen, daemon=True)
    thread.start()
    return thread


def run_attacked(on_state, duration=40.0):
    """The attack must land before the run ends: a lockstep run of 40 s simulated takes a
    few seconds of wall time, time for the attacker's thread to answer even on a loaded
    host (at 8 s it had ended first there; a foreign message ends it at once anyway)."""
    url, stop = unique_url(), threading.Event()
    thread = attack_during(url, on_state, stop)
    try:
        with pytest.raises(SilError) as info:
            run_sil(SilOptions(duration=duration, lcm_url=url, lockstep=True, realtime=False))
    finally:
        stop.set()
        thread.join(5.0)
    return str(info.value)


def test_one_forged_command_ends_a_lockstep_run_naming_it():
    sent = []

    def once(bus, state):
        if not sent and state.utime >= 1_000_000:  # one second in: a command stamped far ahead
            bus.publish("TTURT_THRUST", forged_command(10**12, 10**12))
            sent.append(state.utime)

    message = run_attacked(once)
    assert sent and "foreign traffic on TTURT_THRUST: 1 thrust command(s)" in message, message


def test_forged_60_n_commands_answering_the_awaited_state_are_refused_by_their_source():
    def answer(bus, state):  # the attacker answers every state first, with full thrust
        bus.publish("TTURT_THRUST", forged_command(state.utime, state.utime))

    message = run_attacked(answer)
    assert "foreign traffic on TTURT_THRUST" in message, message


def test_forged_states_stamped_ahead_end_a_lockstep_run_naming_them():
    sent = []

    def flood(bus, state):
        if not sent and state.utime >= 500_000:
            for k in range(1000):
                bus.publish("TTURT_STATE", forged_state(10**10 + k))
            sent.append(1000)

    message = run_attacked(flood)
    assert sent and "foreign traffic on TTURT_" in message, message


def test_a_state_of_another_source_ends_a_lockstep_run_naming_it():
    """A copy of the plant's state, 1 us later, from another sender: nothing about its
    time or pose gives it away, only its source (before, the controller ticked on it)."""
    sent = []

    def copy(bus, state):
        if not sent and state.utime >= 1_000_000:
            state.utime += 1
            state.source += 1
            bus.publish("TTURT_STATE", state.encode())
            sent.append(state.utime)

    message = run_attacked(copy)
    assert sent and "foreign traffic on TTURT_STATE: 1 state(s)" in message and "paired plant" in message, message


def test_two_lockstep_sils_on_one_url_fail_instead_of_spoiling_each_other():
    url = unique_url()
    outcomes = {}

    def one(name):
        try:
            outcomes[name] = run_sil(SilOptions(duration=20.0, lcm_url=url, lockstep=True, realtime=False))
        except SilError as exc:
            outcomes[name] = str(exc)

    threads = [threading.Thread(target=one, args=(n,)) for n in ("a", "b")]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    failures = [o for o in outcomes.values() if isinstance(o, str)]
    assert failures and all("foreign traffic" in f for f in failures), outcomes
    for o in outcomes.values():  # one may have finished before the other started: then it is the quiet run
        if isinstance(o, dict):
            assert o["exit_codes"] == {"tturt-controller": 0, "tturt-sim": 0}


def test_a_signed_sils_report_scores_only_what_the_daemons_accept(tmp_path):
    # A flood of forged unsigned states: the daemons refuse every one; the report had
    # scored them (final 0.0 / mean 0.064 instead of the quiet 0.171 / 1.832).
    from tturt.vehicle.keys import new_key_file

    key = str(new_key_file(tmp_path / "sil.key"))
    # 20 s simulated: the flood lands well inside the run even when a loaded host delays the
    # attacker's thread (at 6 s, CI23's run had ended before the forged set point mattered).
    options = dict(duration=20.0, lockstep=True, realtime=False, key_file=key)
    quiet = run_sil(SilOptions(lcm_url=unique_url(), **options))
    url, stop, sent = unique_url(), threading.Event(), []

    def flood(bus, state):
        if len(sent) < 20:
            for k in range(250):
                bus.publish("TTURT_STATE", forged_state(state.utime + 1 + k))
            sent.append(250)
            # and a set point elsewhere, which a replay that took it would follow
            bus.publish("TTURT_SETPOINT", _node.encode_setpoint(state.utime, np.array([1.0, 0, 0, 0, 0, 0])))

    thread = attack_during(url, flood, stop)
    log = tmp_path / "attacked.lcm"
    try:
        attacked = run_sil(SilOptions(lcm_url=url, log=str(log), **options))
    finally:
        stop.set()
        thread.join(5.0)
    assert sum(sent) == 5000 and attacked["foreign"]["refused_by_signature"] >= 4000 and attacked["tainted"]
    for key_ in ("converged", "final_max_dimless", "mean_error_norm", "switches", "states_in_run", "steady_offset"):
        assert attacked[key_] == quiet[key_], key_
    assert not quiet["tainted"] and quiet["foreign"] == {"commands": 0, "refused_by_signature": 0, "states": 0,
                                                         "undecodable": 0}
    # The log holds the forgeries too: read with the key, it scores what the report does.
    from tturt.model.checks import InputWarning
    from tturt.vehicle.lcmlog import read_log

    verified = read_log(log, key_file=key)
    assert verified.refused_by_signature >= 4000
    metrics = verified.metrics()
    assert metrics["final_max_dimless"] == attacked["final_max_dimless"]
    assert metrics["mean_error_norm"] == attacked["mean_error_norm"]
    with pytest.warns(InputWarning, match="a signed log read without its key"):
        read_log(log)
    # tturt replay --key-file: the forgeries never reach the replayed controller.
    from tturt.vehicle.replay import replay

    replayed = replay(log, key_file=key)
    assert replayed.summary()["same"] and replayed.summary()["ticks"] >= 500
    with pytest.warns(InputWarning, match="a signed log read without its key"):
        unverified = replay(log)
    assert not unverified.summary()["same"]  # it followed the forged set point
    # tturt log export --key-file: the verified messages only, those read_log takes.
    from tturt.vehicle.lcmlog import export_csv

    (tmp_path / "csv").mkdir()
    (tmp_path / "all").mkdir()
    exported = export_csv(log, tmp_path / "csv", key_file=key)["files"]
    assert exported["TTURT_STATE"][1] == len(verified.state_t) and exported["TTURT_SETPOINT"][1] == len(verified.eta_d)
    with pytest.warns(InputWarning, match="a signed log read without its key"):
        everything = export_csv(log, tmp_path / "all")["files"]
    assert everything["TTURT_STATE"][1] >= len(verified.state_t) + 4000  # the forged ones too


def run_clock_paced_attacked(on_state, duration: float = 2.0) -> dict:
    """The report of a clock-paced SIL run while on_state answers each state heard."""
    url, stop = unique_url(), threading.Event()
    thread = attack_during(url, on_state, stop)
    try:
        return run_sil(SilOptions(duration=duration, lcm_url=url, realtime=False))
    finally:
        stop.set()
        thread.join(5.0)


def test_a_clock_paced_sil_counts_foreign_commands_and_is_tainted():
    def answer(bus, state):
        bus.publish("TTURT_THRUST", forged_command(state.utime, state.utime, thrust=-60.0))

    report = run_clock_paced_attacked(answer)
    assert report["tainted"] and report["foreign"]["commands"] > 50, report["foreign"]
    assert report["exit_codes"] == {"tturt-controller": 0, "tturt-sim": 0}


def test_a_clock_paced_sil_under_a_forged_state_flood_counts_them_and_is_tainted():
    """Three forged states after each of the plant's: the harness tells them by their source
    (not the paired plant's), counts them and scores only the plant's (it said nothing of
    them before, and scored them: the report was clean)."""
    def flood(bus, state):
        if list(state.eta) == [1.0, 0, 0.5, 0, 0, 0]:
            return  # one of ours, heard back
        for k in range(1, 4):
            bus.publish("TTURT_STATE", forged_state(state.utime + k))

    report = run_clock_paced_attacked(flood)
    assert report["tainted"] and report["foreign"]["states"] > 150, report["foreign"]  # about 3 x 200 sent
    assert report["foreign"]["states"] <= 3 * report["messages"]["TTURT_STATE"] // 4 + 3
    plant = report["messages"]["TTURT_STATE"] - report["foreign"]["states"]
    assert report["states_in_run"] <= plant < report["foreign"]["states"]  # the forged ones are not scored
    assert report["exit_codes"] == {"tturt-controller": 0, "tturt-sim": 0}


def test_link_faults_in_lockstep_are_refused_before_any_process_starts():
    options = SilOptions(duration=2.0, lockstep=True, sensors={"faults": {"duplicate": 0.1}})
    with pytest.raises(ValueError, match=r"sensors.faults: a lockstep run has no link faults .*duplicate 0.1"):
        options.validate()


def test_a_sil_of_a_controller_that_misjudges_its_servo_runs_as_one():
    """plant.servo_tilt_duration: the states name a 1 s servo, the controller models 0.6 s.
    tturt sil says so to the controller (--no-digest-check); it had refused every state."""
    report = run_sil(SilOptions(duration=20.0, lockstep=True, realtime=False,
                                plant={"servo_tilt_duration": 1.0}))
    assert report["exit_codes"] == {"tturt-controller": 0, "tturt-sim": 0}
    assert report["converged"] and report["switches"] > 0 and not report["tainted"]


def test_daemons_that_disagree_end_the_sil_naming_it(monkeypatch):
    """Files that disagree (here: the mismatch not declared) fail the run, never score it."""
    real = SilOptions.scenario_files

    def undeclared(self):
        scenario, config, summary = real(self)
        return scenario, config, {**summary, "servo_mismatch": False}

    monkeypatch.setattr(SilOptions, "scenario_files", undeclared)
    with pytest.raises(SilError, match="tturt-controller"):
        run_sil(SilOptions(duration=5.0, lockstep=True, realtime=False, lcm_url=unique_url(),
                           plant={"servo_tilt_duration": 1.0}))
