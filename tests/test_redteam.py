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


def test_two_controller_processes_on_one_bus_both_stop_thrusting():
    import time

    import lcm

    from lcm_helpers import unique_url
    from tturt import msgs
    from tturt.daemons import executable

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
