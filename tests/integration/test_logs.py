"""LCM logs without sockets: the daemons' logic (ControllerNode, SimNode) in a loop writes
every message to a log as lcm-logger would, and the log tools read it back: the run's
metrics, `tturt replay`, `tturt log export`. The SIL's own logs are tested in
test_replay.py and test_sil.py."""
import csv
import json
import re

import lcm
import numpy as np
import pytest

import tturt
from tturt import _node, msgs
from tturt.run import metrics
from tturt.vehicle.lcmlog import RUN_CHANNEL, RUN_KIND, decode, export_csv, read_log
from tturt.vehicle.replay import replay
from cli_helpers import tturt_cli

SIM = tturt.SCENARIOS["simulation"]
MS = 1000
#: The logger's clock (CLOCK_REALTIME, us) when the daemons' monotonic clock reads 0.
REALTIME0 = 1_700_000_000_000_000
CONFIG = ("controller:\n  max_thrust: 60\n  tilt_duration: 0.6\n  policy: paper\n"
          "limits:\n  setpoint_speed: .inf\n  setpoint_turn_rate: .inf\n")


def record(path, *, lockstep=True, duration=10.0, after=0.3, config=CONFIG, run_info=False, sign=False, source=77,
           forged=False):
    """A run of the daemons' logic in a loop, logged as lcm-logger would (every message,
    stamped on the logger's own clock 150-300 us after it was sent).

    Lockstep: one tick per state at its utime, the set point before the first state.
    Fixed rate: tturt-sim samples at k * 10 ms (its monotonic clock), the controller ticks
    3 ms after each state arrived. The set point is sent 0.1 ms before tick 19 but
    reaches the controller just after it, so the first active tick is tick 20: a replay
    that took the set point at its utime, or when the logger heard it, would control one
    tick early. The controller stops `duration` s after the set point; the simulator runs
    on for `after` s (no thrust). Returns what the loop saw."""
    node = _node.ControllerNode(_node.parse_controller_config(config), source)
    if forged:  # another sender's state after each of the plant's, which the paired controller refuses
        node.pair_with_plant(1)
    plant = tturt.PlantParams()
    plant.servo.tilt_duration = 0.6
    plant.thrusters.max_thrust = 60.0
    sim = _node.SimNode(_node.make_sim_config(plant, np.array(SIM.eta0)))
    log = lcm.EventLog(str(path), "w", overwrite=True)
    trailer = b"TSG1" + bytes(41)

    def write(now_us, channel, data, delay=150):
        log.write_event(REALTIME0 + now_us + delay, channel, data + (trailer if sign and channel != RUN_CHANNEL else b""))

    base = 0 if lockstep else 5_000_000  # the monotonic clock's reading at the first state
    setpoint_utime = 0 if lockstep else base + 19 * 10 * MS + 3 * MS - 100
    setpoint = _node.encode_setpoint(setpoint_utime, np.array(SIM.eta_d))
    if lockstep:
        write(0, "TTURT_SETPOINT", setpoint)
        node.on_setpoint_packet(setpoint, 0)
        write(0, "TTURT_STATUS", node.status(0))
    if run_info:
        write(0, RUN_CHANNEL, json.dumps({"kind": RUN_KIND, "lockstep": lockstep, "duration": duration,
                                          "start_utime": setpoint_utime, "controller_config": config,
                                          **({"plant_source": 1} if forged else {})}).encode())
    seen = {"utime": [], "eta": [], "start": setpoint_utime, "ticks": 0, "active": []}
    total = duration if lockstep else 0.2 + duration + after
    stopped = False
    for k in range(round(total / 0.01)):
        now = base + k * 10 * MS
        [state] = sim.sample(now)
        write(now, "TTURT_STATE", state)
        seen["utime"].append(msgs.vehicle_state_t.decode(state).utime)
        seen["eta"].append(msgs.vehicle_state_t.decode(state).eta)
        command = None
        if lockstep:
            node.on_state_packet(state, now)
            command = node.tick(now)
            write(now, "TTURT_THRUST", command, delay=300)
            if forged:  # the plant's state, 2 cm aside and 1 ms later: plausible in every way but its source
                real = msgs.vehicle_state_t.decode(state)
                fake = _node.encode_vehicle_state(now + 1000, np.array(real.eta) + [0.02, 0, 0, 0, 0, 0],
                                                  np.array(real.nu), real.alpha, 99)
                write(now + 1000, "TTURT_STATE", fake, delay=400)
                node.on_state_packet(fake, now)  # the paired controller refuses it: no tick
        else:
            node.on_state_packet(state, now + 200)
            tick = now + 3 * MS
            if k == 19:
                write(setpoint_utime, "TTURT_SETPOINT", setpoint)
            if not stopped and tick >= setpoint_utime + round(duration * 1e6):
                command, stopped = node.stop_command(tick), True
            elif not stopped:
                command = node.tick(tick)
                seen["ticks"] += 1
                if node.status_due():
                    write(tick, "TTURT_STATUS", node.status(tick))
            if command is not None:
                write(tick, "TTURT_THRUST", command, delay=300)
            if k == 19:
                node.on_setpoint_packet(setpoint, tick + 500)  # after the tick
        if command is not None:
            decoded = msgs.thrust_command_t.decode(command)
            if decoded.state_utime > 0:
                seen["active"].append(decoded.state_utime)
            sim.on_thrust_packet(command)
        for _ in range(10):
            sim.advance()
    if lockstep:
        seen["ticks"] = k + 1
        write(now, "TTURT_THRUST", node.stop_command(now), delay=400)
    log.close()
    return {**seen, "utime": np.array(seen["utime"]), "eta": np.array(seen["eta"])}


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("logs")
    out = {}
    for name, options in {"lockstep": dict(lockstep=True), "fixed": dict(lockstep=False),
                          "fixed_info": dict(lockstep=False, run_info=True), "signed": dict(lockstep=True, sign=True),
                          "lockstep_info": dict(lockstep=True, run_info=True)}.items():
        path = folder / f"{name}.lcm"
        out[name] = (path, record(path, **options))
    config = folder / "controller.yaml"
    config.write_text(CONFIG)
    out["config"] = config
    return out


# --- replay ------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["lockstep", "fixed", "signed"])
def test_a_replay_with_the_recording_configuration_commands_what_was_logged(logs, name):
    path, seen = logs[name]
    if name == "signed":  # a configuration without the key: the log is read unverified, and told so
        with pytest.warns(tturt.model.checks.InputWarning, match="a signed log read without its key"):
            result = replay(path, logs["config"])
    else:
        result = replay(path, logs["config"])
    summary = result.summary()
    assert summary["mode"] == ("fixed-rate" if name == "fixed" else "lockstep")  # inferred: no run description
    assert summary["same"] and summary["largest_difference"] == 0.0, summary
    assert summary["ticks"] == seen["ticks"]  # every tick, the stop command besides
    assert result.stop[-1] and np.count_nonzero(result.stop) == 1
    assert np.abs(result.logged["thrust"]).max() > 1.0  # it controlled
    assert summary["notes"] == []


def test_the_fixed_rate_replay_gives_each_tick_its_inputs(logs):
    """The set point was sent before tick 19 and reached the controller after it: the
    replay controls from tick 20, as the log did, each tick from the state it used."""
    result = replay(logs["fixed"][0], logs["config"])
    active = result.logged["state_utime"] > 0
    assert not active[:20].any() and active[20]
    np.testing.assert_array_equal(result.replayed["state_utime"], result.logged["state_utime"])


def test_a_log_without_its_configuration_needs_one(logs):
    with pytest.raises(ValueError, match="does not record its controller's configuration.*--controller-config"):
        replay(logs["lockstep"][0])
    assert replay(logs["fixed_info"][0]).summary()["same"]  # the run's description carries it


def test_another_configuration_shows_what_it_would_have_commanded(logs, tmp_path):
    other = tmp_path / "pd.yaml"
    other.write_text(CONFIG.replace("policy: paper", "policy: paper\n  law: pd"))
    summary = replay(logs["lockstep"][0], other).summary()
    assert not summary["same"] and summary["largest_difference"] > 1.0
    first = summary["first_difference"]
    assert first["tick"] == 0 and first["logged"]["thrust"] != first["replayed"]["thrust"]  # PD-SMC vs PD from the start
    assert summary["controller_config"] == str(other)


def test_the_replay_command(logs, tmp_path):
    path = logs["fixed_info"][0]
    proc = tturt_cli("replay", path, "--json", tmp_path / "r.json", "--csv", tmp_path / "r.csv")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["same"] and summary == {**json.loads((tmp_path / "r.json").read_text())}
    assert "are the logged ones" in proc.stderr
    with open(tmp_path / "r.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == summary["ticks"] + 1 and float(rows[100]["logged_thrust_0"]) == float(rows[100]["replayed_thrust_0"])
    other = tmp_path / "slow.yaml"
    other.write_text(CONFIG.replace("tilt_duration: 0.6", "tilt_duration: 1.2"))
    proc = tturt_cli("replay", path, "--controller-config", other)
    assert proc.returncode == 3 and "differ, the first at tick" in proc.stderr, proc.stderr


# --- the run's metrics ---------------------------------------------------------------

def test_a_logs_metrics_are_those_of_its_run_not_of_every_state_heard(logs):
    """The issue's 0.0598 vs 0.0767: the log's result took every state the logger heard,
    from before the set point to after the controller stopped (the vehicle drifting with
    no thrust), so its final error was not the run's. The run is the states from its
    first set point for its duration, timed by their utime."""
    path, seen = logs["fixed_info"]
    log = read_log(path)
    got = log.metrics()
    utimes, start = seen["utime"], seen["start"]
    in_run = (utimes >= start) & (utimes < start + 10_000_000)
    expected = metrics.run_metrics((utimes[in_run] - start) * 1e-6,
                                   metrics.dimensionless_errors(seen["eta"][in_run], SIM.eta_d), got["switches"])
    offset = got["steady_offset"]
    assert expected.pop("steady_offset") is None  # magnitudes alone give none
    assert {k: got[k] for k in expected} == expected and got["states"] == np.count_nonzero(in_run) == 1000
    assert got["switches"] >= 2
    # The steady offset: |mean e| over the run's last 10 s, all of this 10 s run (NumPy, angles wrapped).
    e = np.asarray(SIM.eta_d) - seen["eta"][in_run]
    e[:, 3:] = np.angle(np.exp(1j * e[:, 3:]))
    np.testing.assert_allclose(offset, np.abs(e.mean(axis=0)), rtol=1e-9, atol=1e-15)
    result = log.as_result()
    assert result.metrics() == {k: got[k] for k in result.metrics()}
    assert len(result.t) == 1000 and result.t[0] == pytest.approx(0.0071)  # the first state after the set point
    every_state = metrics.dimensionless_errors(log.eta, SIM.eta_d)
    assert every_state[-1].max() != got["final_max_dimless"]  # the drift after the stop is not the run


@pytest.mark.parametrize("name", ["fixed", "lockstep"])
def test_without_a_description_the_run_is_what_the_controller_answered(logs, name):
    """From the first to the last state a command was computed from (state_utime; 0
    means none, so a lockstep run's first state, stamped 0, is not among them)."""
    path, seen = logs[name]
    log = read_log(path)
    bounds = log.run_bounds()
    active = [u for u in seen["active"] if u > 0]
    assert (bounds["start_utime"], bounds["end_utime"], bounds["duration"]) == (active[0], active[-1], None)
    assert log.metrics()["states"] == len(active) == 999


def test_a_lockstep_logs_metrics_are_tturt_simulates(logs):
    """The states of a lockstep run are the simulator's ticks: the same metrics."""
    reference = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.6, max_thrust=60.0, t_end=10.0)
    got = read_log(logs["lockstep_info"][0]).metrics()
    assert got["states"] == 1000 and got["converged"] == reference.converged
    assert got["final_max_dimless"] == pytest.approx(reference.final_max_dimless, rel=0, abs=1e-9)
    assert got["mean_error_norm"] == pytest.approx(reference.mean_error_norm, rel=0, abs=1e-9)
    assert got["switches"] == reference.switches


def test_read_log_takes_the_commands_fields(logs):
    log = read_log(logs["lockstep"][0])
    assert log.controller_source() == 77 and log.run_info is None
    assert log.thrust_valid_us[-1] == 0 and np.all(log.thrust_valid_us[:-1] > 0)  # the stop command last
    np.testing.assert_array_equal(log.thrust_utime[:-1], log.state_utime)  # lockstep: a tick at each state's utime


# --- export --------------------------------------------------------------------------

def test_export_writes_one_csv_per_channel_that_reads_back_exactly(logs, tmp_path):
    path = logs["fixed_info"][0]
    written = export_csv(path, tmp_path)
    log = read_log(path)
    assert set(written["files"]) == {"TTURT_STATE", "TTURT_SETPOINT", "TTURT_THRUST", "TTURT_STATUS", RUN_CHANNEL}
    assert written["skipped"] == {}
    assert b"\r" not in (tmp_path / "TTURT_STATE.csv").read_bytes()  # tturt's one line ending
    with open(tmp_path / "TTURT_STATE.csv") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [[float(x) for x in row] for row in reader]
    assert header == ["log_utime", "log_t", "utime", *[f"eta_{i}" for i in range(6)], *[f"nu_{i}" for i in range(6)],
                      "alpha", "source", "vehicle_digest", "servo_digest"]
    table = np.array(rows)
    # the plant's id and digests, as tturt-sim's logic states them (the 63-bit digests exact in the text)
    with open(tmp_path / "TTURT_STATE.csv") as f:
        last = next(csv.reader(f.readlines()[1:2]))
    plant = tturt.PlantParams()
    assert [int(x) for x in last[-3:]] == [1, _node.vehicle_digest(plant.vehicle), _node.servo_digest(0.6)]
    assert len(table) == len(log.state_t) == written["files"]["TTURT_STATE"][1]
    np.testing.assert_array_equal(table[:, 3:9], log.eta)  # shortest exact form: bit for bit
    np.testing.assert_array_equal(table[:, 2].astype(np.int64), log.state_utime)
    with open(tmp_path / "TTURT_THRUST.csv") as f:
        header = next(csv.reader(f))
    assert header[2:] == ["utime", "state_utime", "thrust_0", "thrust_1", "thrust_2", "thrust_3", "alpha_command",
                          "configuration", "tilting", "valid_us", "source"]
    assert json.loads((tmp_path / "run.json").read_text())["kind"] == RUN_KIND


def test_the_export_command(logs, tmp_path):
    proc = tturt_cli("log", "export", logs["signed"][0], "--csv", tmp_path / "csv")
    assert proc.returncode == 0, proc.stderr
    written = ["TTURT_SETPOINT.csv", "TTURT_STATE.csv", "TTURT_STATUS.csv", "TTURT_THRUST.csv"]
    assert sorted(p.name for p in (tmp_path / "csv").iterdir()) == [".tturt-manifest.json", *written]
    assert json.loads((tmp_path / "csv" / ".tturt-manifest.json").read_text())["written"] == written
    proc = tturt_cli("log", "metrics", logs["fixed_info"][0])
    assert proc.returncode == 0 and json.loads(proc.stdout)["states"] == 1000, proc.stderr


# --- bad input ------------------------------------------------------------------------

def test_decode_takes_a_signature_trailer_and_nothing_else():
    data = _node.encode_setpoint(5, np.zeros(6))
    assert decode(msgs.setpoint_t, data + b"TSG1" + bytes(41))[1] == data
    for bad in (data + b"x", data[:-1], b"", b"TSG1" + bytes(41)):
        with pytest.raises(ValueError, match="setpoint_t"):
            decode(msgs.setpoint_t, bad)


def bad_logs(tmp_path):
    empty = tmp_path / "empty.lcm"
    lcm.EventLog(str(empty), "w", overwrite=True).close()
    garbage = tmp_path / "garbage.lcm"
    garbage.write_bytes(b"this is not an LCM log at all" * 10)
    no_states = tmp_path / "no_states.lcm"
    log = lcm.EventLog(str(no_states), "w", overwrite=True)
    log.write_event(REALTIME0, "TTURT_SETPOINT", _node.encode_setpoint(0, np.zeros(6)))
    log.close()
    return {"missing": (tmp_path / "nope.lcm", "no such file"), "folder": (tmp_path, "is a folder"),
            "empty": (empty, "empty LCM log"), "garbage": (garbage, "not an LCM log"),
            "no_states": (no_states, "no")}


@pytest.mark.parametrize("case", ["missing", "folder", "empty", "garbage", "no_states"])
@pytest.mark.slow
def test_bad_logs_are_one_line_errors_with_exit_2(tmp_path, case):
    path, message = bad_logs(tmp_path)[case]
    for args in (("replay", path), ("log", "export", path, "--csv", tmp_path / "out"), ("log", "metrics", path),
                 ("log", "plot", path, "--out", tmp_path / "p.png")):
        if case == "no_states" and args[0] == "log" and args[1] == "export":
            continue  # a log with a set point alone exports it
        proc = tturt_cli(*args)
        assert proc.returncode == 2, (args, proc.stdout, proc.stderr)
        assert message in proc.stderr and "Traceback" not in proc.stderr, (args, proc.stderr)
        assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_replay_refuses_a_missing_configuration_file(logs, tmp_path):
    proc = tturt_cli("replay", logs["lockstep"][0], "--controller-config", tmp_path / "none.yaml")
    assert proc.returncode == 2 and "none.yaml: no such file" in proc.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller:\n  tilt_duraton: 1\n")
    proc = tturt_cli("replay", logs["lockstep"][0], "--controller-config", bad)
    assert proc.returncode == 2 and "tilt_duraton" in proc.stderr and "Traceback" not in proc.stderr


# --- damaged logs: read what is readable, say what is not (fresh-clone review) --------------

def damaged_logs(source, tmp_path):
    data = source.read_bytes()
    appended = tmp_path / "appended.lcm"
    appended.write_bytes(data + np.random.default_rng(0).bytes(3000))
    cut = tmp_path / "cut.lcm"
    cut.write_bytes(data[:-37])  # the last event cut short
    return {"appended": (appended, 3000), "cut": (cut, None)}


@pytest.mark.parametrize("case", ["appended", "cut"])
@pytest.mark.slow
def test_a_damaged_log_is_read_up_to_its_damage_with_one_warning(logs, tmp_path, case):
    source = logs["lockstep_info"][0]
    path, lost = damaged_logs(source, tmp_path)[case]
    whole = read_log(source)
    with pytest.warns(tturt.model.checks.InputWarning, match="could not be read"):
        damaged = read_log(path)
    assert len(damaged.state_t) >= len(whole.state_t) - 1 and len(damaged.thrust_t) >= len(whole.thrust_t) - 1
    for args, code in ((("log", "metrics", path), 0), (("log", "export", path, "--csv", tmp_path / "csv"), 0),
                       (("log", "plot", path, "--out", tmp_path / "p.png"), 0), (("replay", path), 0)):
        proc = tturt_cli(*args)
        assert proc.returncode == code, (args, proc.stderr)
        assert "Invalid header" not in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
        warnings = [line for line in proc.stderr.splitlines() if "warning" in line]
        assert len(warnings) == 1, (args, proc.stderr)
        assert warnings[0].startswith(f"tturt: warning: {path}: a damaged or cut LCM log: ")
        unread = int(re.search(r"LCM log: (\d+) of its (\d+) bytes could not be read", warnings[0]).group(1))
        # LCM's reader also drops the event just before the damage (it checks the header after it).
        assert unread >= (lost or 1) and unread < (lost or 0) + 2000


def test_a_whole_log_gives_no_warning_and_the_events_lcm_reads(logs, recwarn):
    from tturt.vehicle.lcmlog import read_events

    path = logs["fixed_info"][0]
    ours = list(read_events(path))
    theirs = [(e.timestamp, e.channel, e.data) for e in lcm.EventLog(str(path), "r")]
    assert ours == theirs and not [w for w in recwarn if "could not be read" in str(w.message)]
    proc = tturt_cli("log", "metrics", path)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


def test_damage_between_events_is_skipped_to_the_next_event(logs, tmp_path):
    from tturt.vehicle.lcmlog import read_events

    source = logs["lockstep"][0]
    events = [(e.timestamp, e.channel, e.data) for e in lcm.EventLog(str(source), "r")]
    data = source.read_bytes()
    first = 4 + 8 + 8 + 4 + 4 + len(events[0][1]) + len(events[0][2])  # where the second event starts
    path = tmp_path / "middle.lcm"
    path.write_bytes(data[:first] + b"\x00junk" * 20 + data[first:])
    with pytest.warns(tturt.model.checks.InputWarning, match=r"\d+ of its \d+ bytes could not be read"):
        read = list(read_events(path))
    # LCM's reader skips to the next event; the one before the damage goes with it.
    assert read[-(len(events) - 2):] == events[2:] and len(events) - 2 <= len(read) <= len(events)


def test_a_log_of_tturt_0_3_is_refused_naming_its_format(tmp_path):
    """0.4 gave states a source and digests: a 0.3 state (its fingerprint, utime, eta, nu,
    alpha) is no longer decodable, and the tools say why instead of 'no states'."""
    import struct

    from tturt.model.checks import InputWarning
    from tturt.vehicle.lcmlog import OLDER_FORMATS

    [old] = [f for f, kind in OLDER_FORMATS.items() if kind == "vehicle_state_t"]
    assert old != msgs.vehicle_state_t._get_packed_fingerprint()
    path = tmp_path / "old.lcm"
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for k in range(5):
        log.write_event(REALTIME0 + k * 10_000, "TTURT_STATE", old + struct.pack(">q13d", k * 10_000, *[0.0] * 13))
    log.close()
    with pytest.raises(ValueError, match=r"old.lcm: 5 vehicle_state_t of tturt 0.3's format .* read the log with tturt 0.3"):
        read_log(path)
    proc = tturt_cli("log", "metrics", path, timeout=60)
    assert proc.returncode == 2 and "tturt 0.3's format" in proc.stderr and "Traceback" not in proc.stderr
    # among states of this tturt: read, with a warning
    record(tmp_path / "new.lcm", duration=1.0)
    mixed = lcm.EventLog(str(tmp_path / "mixed.lcm"), "w", overwrite=True)
    for event in lcm.EventLog(str(tmp_path / "new.lcm"), "r"):
        mixed.write_event(event.timestamp, event.channel, event.data)
    mixed.write_event(REALTIME0 + 5 * 10**6, "TTURT_STATE", old + struct.pack(">q13d", 0, *[0.0] * 13))
    mixed.close()
    with pytest.warns(InputWarning, match="1 vehicle_state_t of tturt 0.3's format"):
        assert len(read_log(tmp_path / "mixed.lcm").state_t) == len(read_log(tmp_path / "new.lcm").state_t) > 50


def test_replay_takes_only_the_recorded_plants_states(tmp_path):
    """A lockstep log with another sender's states between the plant's: the recording
    controller was paired and refused them without a tick, and so does the replay (it had
    ticked on each)."""
    path = tmp_path / "forged.lcm"
    record(path, lockstep=True, run_info=True, forged=True, duration=3.0)
    summary = replay(path).summary()
    assert summary["same"] and summary["largest_difference"] == 0.0, summary
    log = read_log(path)
    assert log.plant_source() == 1 and (~log.own_states()).sum() > 100  # the forged ones, told apart
