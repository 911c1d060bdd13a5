"""What a red-team campaign broke in the vehicle daemon, as regression tests: each of
these failed before its fix."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_a_fragment_header_flood_neither_grows_memory_nor_starves_the_loop(tmp_path):
    """20,000 first fragments of 64 MB messages that never complete: before, the
    controller (SCHED_FIFO, every future page locked) grew to 145 MB resident and stopped
    commanding for seconds; now LCM's receive thread runs at normal priority and only
    the memory mapped at start is locked."""
    out = tmp_path / "flood.json"
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "flood.py"), "--count", "20000", "--json", str(out)],
                          capture_output=True, text=True, timeout=120)
    report = json.loads(out.read_text())
    assert report["peak_rss_mb"] <= 32.0, report  # the target (docs/daemon.md: 22.4 MB measured)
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


def test_a_command_expires_after_its_validity_not_half_a_second_later():
    """Before, the sim held the last command for its 0.5 s timeout after a kill -9 of
    the controller; now each command carries its validity (3 control ticks)."""
    import numpy as np

    import tturt
    from tturt import _node

    params = tturt.PlantParams()
    sim = _node.SimNode(_node.make_sim_config(params, np.zeros(6)))  # command_timeout 0.5 s
    command = _node.encode_thrust_command(0, 0, np.full(4, 10.0), 0.0, tturt.Configuration.HORIZONTAL, False,
                                          valid_us=30_000)
    sim.on_thrust_packet(command)
    held = []
    for step in range(60):  # 1 ms steps
        held.append(bool(np.any(sim.applied_thrust)))
        sim.advance()
    assert held[:31] == [True] * 31 and not any(held[31:])  # 30 ms, then zero
    legacy = _node.encode_thrust_command(0, 0, np.full(4, 10.0), 0.0, tturt.Configuration.HORIZONTAL, False)
    sim.on_thrust_packet(legacy)  # no validity: the sim's own timeout
    for _ in range(400):
        sim.advance()
    assert np.any(sim.applied_thrust)


def test_the_controller_says_how_long_its_commands_are_valid():
    from tturt import _node, msgs

    node = _node.ControllerNode(_node.parse_controller_config("loop:\n  rate: 200\n"), 77)
    command = msgs.thrust_command_t.decode(node.tick(0))
    assert command.valid_us == 15_000 and command.source == 77  # 3 ticks at 200 Hz


def test_a_second_controller_on_the_thrust_channel_stops_the_thrust():
    import numpy as np

    import tturt
    from tturt import _node, msgs

    ms = 1000
    node = _node.ControllerNode(_node.parse_controller_config("controller:\n  tilt_duration: 0\n"), 11)
    node.on_setpoint_packet(_node.encode_setpoint(0, np.array([0.5, 0, 0, 0, 0, 0])), 0)
    node.on_state_packet(_node.encode_vehicle_state(1000 * ms, np.zeros(6), np.zeros(6), 0.0), 1000 * ms)
    own = node.tick(1001 * ms)
    assert any(msgs.thrust_command_t.decode(own).thrust)
    node.on_thrust_packet(own, 1002 * ms)  # its own command heard back: fine
    node.on_state_packet(_node.encode_vehicle_state(1003 * ms, np.zeros(6), np.zeros(6), 0.0), 1003 * ms)
    assert any(msgs.thrust_command_t.decode(node.tick(1004 * ms)).thrust)
    other = _node.encode_thrust_command(1005 * ms, 0, np.full(4, 5.0), 0.0, tturt.Configuration.HORIZONTAL, False,
                                        30_000, 99)
    node.on_thrust_packet(other, 1005 * ms)
    node.on_state_packet(_node.encode_vehicle_state(1006 * ms, np.zeros(6), np.zeros(6), 0.0), 1006 * ms)
    assert not any(msgs.thrust_command_t.decode(node.tick(1007 * ms)).thrust)
    status = msgs.controller_status_t.decode(node.status(1007 * ms))
    assert status.faults & msgs.controller_status_t.FAULT_SECOND_CONTROLLER and status.foreign_commands == 1
    # Gone for longer than limits.second_controller_hold (1 s): control resumes.
    node.on_state_packet(_node.encode_vehicle_state(2010 * ms, np.zeros(6), np.zeros(6), 0.0), 2010 * ms)
    assert any(msgs.thrust_command_t.decode(node.tick(2011 * ms)).thrust)


@pytest.mark.lcm
def test_two_controller_processes_on_one_bus_both_stop_thrusting():
    import time

    import lcm

    from lcm_helpers import unique_url
    from tturt import msgs
    from tturt.vehicle.daemons import executable

    url = unique_url()
    processes = [subprocess.Popen([str(executable("tturt-controller")), "--lcm-url", url, "--quiet", "--no-realtime"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for _ in range(2)]
    lc = lcm.LCM(url)
    faults = []
    lc.subscribe("TTURT_STATUS", lambda channel, data: faults.append(msgs.controller_status_t.decode(data).faults))
    try:
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline and len(faults) < 40:
            lc.handle_timeout(50)
    finally:
        for p in processes:
            p.terminate()
            p.wait(10)
    flag = msgs.controller_status_t.FAULT_SECOND_CONTROLLER
    assert len(faults) >= 40 and sum(bool(f & flag) for f in faults[-20:]) >= 18, faults


# --- fault injection in tturt-sim: the daemons' logic in a deterministic loop --------

def closed_loop(seconds=40.0, config="controller:\n  policy: paper\n", **faults):
    """ControllerNode and SimNode closed on the shared clock, 100 Hz, states through the
    injected link faults; returns (controller status, sim)."""
    import numpy as np

    import tturt
    from tturt import _node, msgs

    paper = tturt.SCENARIOS["simulation"]
    controller = _node.ControllerNode(_node.parse_controller_config(config))
    sim = _node.SimNode(_node.make_sim_config(tturt.PlantParams(), np.array(paper.eta0), **faults))
    controller.on_setpoint_packet(_node.encode_setpoint(0, np.array(paper.eta_d)), 0)
    for k in range(int(round(seconds * 1000))):  # 1 ms physics steps; the controller ticks every 10
        now = k * 1000
        for state in sim.sample(now):
            controller.on_state_packet(state, now)
        if k % 10 == 0:
            sim.on_thrust_packet(controller.tick(now))
        sim.advance()
    return msgs.controller_status_t.decode(controller.status(int(seconds * 1e6))), sim


def converged(sim) -> bool:
    import numpy as np

    import tturt

    d = tturt.run.simulation.dimensionless_errors(np.array(sim.eta).reshape(1, 6), tturt.SCENARIOS["simulation"].eta_d)
    return bool(np.max(d) < 1.0)


def test_it_converges_with_30_percent_of_the_states_lost():
    status, sim = closed_loop(loss=0.3, fault_seed=4)
    assert 0.25 < sim.lost / 4000 < 0.35 and status.states_received == 4000 - sim.lost
    assert converged(sim) and status.rejected_states == 0


def test_it_converges_with_50_ms_of_delay_and_flags_a_delay_beyond_the_timeout():
    status, sim = closed_loop(sensor_delay=0.05)
    assert converged(sim) and abs(status.state_delay - 0.05) < 1e-3
    status, sim = closed_loop(seconds=2.0, sensor_delay=0.15)  # older than the 0.1 s timeout on arrival
    from tturt import msgs

    assert status.faults & msgs.controller_status_t.FAULT_STATE_DELAYED and not status.active


def test_duplicates_reordering_and_bursts_are_counted_as_documented():
    status, sim = closed_loop(seconds=10.0, duplicate=0.2, fault_seed=9)
    assert sim.duplicated > 100 and status.duplicate_states == sim.duplicated  # each one seen and set apart
    status, sim = closed_loop(seconds=10.0, reorder=0.1, fault_seed=9)
    # Each delayed state arrives after the next one (older than the state in force), unless
    # that next one was delayed too (two in a row: the first is then not overtaken).
    assert sim.reordered > 50 and 0.8 * sim.reordered <= status.reordered_states <= sim.reordered
    status, sim = closed_loop(seconds=20.0, duplicate=0.2, reorder=0.1, burst=0.01, burst_length=20, fault_seed=9)
    heard = status.states_received + status.duplicate_states + status.reordered_states
    in_flight = 2000 + sim.duplicated - sim.lost - heard  # still delayed at the end: a state and its copy at most
    assert sim.lost > 100 and 0 <= in_flight <= 2  # every other message is one of these
    assert status.rejected_states == 0 and not status.faults & 8  # none of it is bad input


def test_the_faults_are_seeded():
    a = closed_loop(seconds=5.0, loss=0.2, duplicate=0.1, fault_seed=1)[1]
    b = closed_loop(seconds=5.0, loss=0.2, duplicate=0.1, fault_seed=1)[1]
    c = closed_loop(seconds=5.0, loss=0.2, duplicate=0.1, fault_seed=2)[1]
    assert (a.lost, a.duplicated, list(a.eta)) == (b.lost, b.duplicated, list(b.eta))
    assert (a.lost, a.duplicated) != (c.lost, c.duplicated)


@pytest.mark.lcm
def test_sil_forwards_the_link_faults_to_tturt_sim():
    from lcm_helpers import unique_url
    from tturt.vehicle.sil import SilOptions, run_sil

    options = SilOptions(duration=3.0, lcm_url=unique_url(), sensors={"faults": {"loss": 0.3, "duplicate": 0.1,
                                                                                 "seed": 3}})
    scenario_text, _, _ = options.scenario_files()
    assert "loss: 0.3" in scenario_text and "duplicate: 0.1" in scenario_text
    report = run_sil(options)
    assert report["exit_codes"] == {"tturt-controller": 0, "tturt-sim": 0}
    # At 100 Hz for 3 s (and the start-up before it), 30 % lost: the run went on; how many
    # were heard depends on the start-up time, so only a floor.
    assert report["messages"]["TTURT_STATE"] > 150 and report["rejected"]["states"] == 0


def test_a_forged_set_point_far_away_moves_the_tracked_one_at_the_limited_speed():
    """Before, any set point inside the workspace was obeyed at once (a forged one put the
    vehicle 10.7 m off); the tracked set point now moves at limits.setpoint_speed."""
    import numpy as np

    import tturt
    from tturt import _node

    paper = tturt.SCENARIOS["simulation"]
    controller = _node.ControllerNode(_node.parse_controller_config("controller:\n  policy: paper\n"))
    sim = _node.SimNode(_node.make_sim_config(tturt.PlantParams(), np.array(paper.eta_d)))  # at the set point
    controller.on_setpoint_packet(_node.encode_setpoint(0, np.array(paper.eta_d)), 0)
    path = []
    for k in range(1000):  # 10 s; after 1 s a forged set point 9 m away
        if k == 100:
            controller.on_setpoint_packet(_node.encode_setpoint(0, np.array([9.0, 0, 0.3, 0, 0, 0])), k * 10_000)
        for state in sim.sample(k * 10_000):
            controller.on_state_packet(state, k * 10_000)
        sim.on_thrust_packet(controller.tick(k * 10_000))
        for _ in range(10):
            sim.advance()
        path.append(sim.eta[0])
    # 9 s at 0.5 m/s after the forged set point: at most 4.5 m, however hard the law pulls.
    assert path[-1] < 4.5 + 0.3 and path[199] < 0.5 + 0.3
    assert max(np.diff(path)) < 0.5 * 0.01 * 3  # never faster than the tracked set point, by much


# --- no datagram crashes a tturt tool ------------------------------------------------

def _crash_datagrams(port: int) -> None:
    """A normal state, then a datagram that ends in the channel name with no NUL: lcm 1.5.3's
    Python subscriber segfaults on the second one (the C library refuses it)."""
    import socket
    import struct

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
        s.sendto(struct.pack(">II", 0x4C433032, 1) + b"TTURT_STATE\0" + b"x" * 40, ("239.255.76.67", port))
        s.sendto(struct.pack(">II", 0x4C433032, 2) + b"TTURT_STATE", ("239.255.76.67", port))


@pytest.mark.lcm
def test_the_crash_datagrams_really_crash_a_plain_python_subscriber():
    """The attack is real: without tturt's listener a Python subscriber dies (SIGSEGV)."""
    import time

    from lcm_helpers import unique_url

    url = unique_url()
    port = int(url.split(":")[2].split("?")[0])
    code = "\n".join([
        "import lcm, time",
        f"lc = lcm.LCM({url!r})",
        "lc.subscribe('TTURT_STATE', lambda c, d: None)",
        "print('ready', flush=True)",
        "end = time.time() + 10",
        "while time.time() < end: lc.handle_timeout(50)",
        "print('survived', flush=True)"])
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    assert proc.stdout.readline().strip() == "ready"  # subscribed, however loaded the machine
    deadline = time.monotonic() + 8.0
    while proc.poll() is None and time.monotonic() < deadline:
        _crash_datagrams(port)
        time.sleep(0.1)
    proc.stdout.close()
    assert proc.wait(20) == -11  # killed by the datagram: SIGSEGV


@pytest.mark.lcm
def test_tturt_s_listener_and_the_sil_survive_the_crash_datagrams():
    import time

    from lcm_helpers import unique_url
    from tturt.vehicle.daemons import LcmBus
    from tturt.vehicle.sil import SilOptions, run_sil

    url = unique_url()
    port = int(url.split(":")[2].split("?")[0])
    bus = LcmBus(url)
    heard = []
    bus.subscribe("TTURT_STATE", lambda channel, data: heard.append(data))
    _crash_datagrams(port)
    bus.publish("TTURT_STATE", b"after")
    deadline = time.monotonic() + 5.0
    while b"after" not in heard and time.monotonic() < deadline:
        bus.handle_timeout(50)
    assert heard[0].endswith(b"x" * 40) and b"after" in heard  # the first taken, the bad one refused, then on

    import threading

    done = threading.Event()

    def attack():
        while not done.wait(0.05):
            _crash_datagrams(port)

    thread = threading.Thread(target=attack, daemon=True)
    thread.start()
    try:
        report = run_sil(SilOptions(duration=5.0, lcm_url=url, realtime=False))
    finally:
        done.set()
        thread.join(5.0)
    assert report["exit_codes"] == {"tturt-controller": 0, "tturt-sim": 0}
    assert report["undecodable"] > 10  # the good-looking half of each pair: heard, counted, not fatal


@pytest.mark.lcm
def test_the_sim_stops_the_thrusters_within_a_commands_validity_after_a_kill_9_of_the_controller(tmp_path):
    """The real processes: tturt-controller holds the vehicle against a steady 20 N push
    along x, then dies by SIGKILL (no clean-up, no last zero command). The thrusters'
    force, read back from tturt-sim's states (m u_dot + drag - push, noise off), falls to
    zero within the last command's validity plus one control tick (and one state
    interval, the resolution of the reading)."""
    import os
    import signal
    import time

    import numpy as np

    from lcm_helpers import Bus, start, stop, unique_url
    from tturt import msgs
    from tturt.model.library import load_vehicle

    url, push = unique_url(), 20.0
    config = tmp_path / "c.yaml"
    config.write_text("loop:\n  rate: 100\ncontroller:\n  tilt_duration: 0\n  policy: paper\n")
    bus = Bus(url)
    bus.listen("TTURT_STATE", msgs.vehicle_state_t)
    bus.listen("TTURT_THRUST", msgs.thrust_command_t)
    sim = start("tturt-sim", "--lcm-url", url, "--tilt-duration", "0", "--body-wrench", str(push), "0", "0", "0", "0",
                "0", "--quiet")
    controller = start("tturt-controller", "--config", str(config), "--lcm-url", url)
    setpoint = msgs.setpoint_t()
    setpoint.eta_d = [0.0] * 6

    def holding():
        setpoint.utime = time.monotonic_ns() // 1000
        bus.publish("TTURT_SETPOINT", setpoint)
        return sum(abs(sum(c.thrust)) > 10.0 for _, c in bus.received["TTURT_THRUST"][-100:]) == 100

    try:
        assert bus.wait_for(holding, timeout=20.0)  # a second of steady thrust against the push
        os.kill(controller.pid, signal.SIGKILL)
        bus.pump(0.5)
    finally:
        stop(sim)
        stop(controller, signal.SIGKILL)
    last = bus.received["TTURT_THRUST"][-1][1]
    assert abs(sum(last.thrust)) > 10.0 and last.valid_us == 30_000  # died pushing: 3 ticks at 100 Hz
    states = [s for _, s in bus.received["TTURT_STATE"]]
    t = np.array([s.utime for s in states]) * 1e-6
    u = np.array([s.nu[0] for s in states])
    vehicle = load_vehicle("tturt")
    mid = 0.5 * (u[1:] + u[:-1])
    # States come every 10 ms of simulated time (100 Hz); their stamps carry the host's jitter.
    force = vehicle.mass[0] * np.diff(u) / 0.01 + vehicle.quadratic_damping[0] * np.abs(mid) * mid - push
    before = t[1:] < last.utime * 1e-6
    # The thrusters pushed back until the end: in most of the last 20 intervals (on a loaded
    # machine a controller late past its command's 30 ms validity has the sim stop them for
    # an interval, as designed; a CI run saw one such zero).
    assert np.count_nonzero(np.abs(force[before][-20:]) > 10.0) >= 15, force[before][-20:]
    deadline = last.utime * 1e-6 + last.valid_us * 1e-6 + 0.01 + 0.01  # + one tick, + one state interval
    late = t[:-1] >= deadline  # intervals that start after it
    assert late.sum() >= 20 and np.abs(force[late]).max() < 0.5, force[~before][:8]
