"""tturt-controller's loop logic in-process: raw packets and explicit monotonic times
in, decoded messages out. No sockets, no sleeping."""
import itertools
import math

import numpy as np
import pytest

import tturt
from tturt import _node, msgs

Status = msgs.controller_status_t
SIM = tturt.SCENARIOS["simulation"]
MS = 1000  # us


#: The tests below use small made-up utimes and poses that jump: they judge staleness by
#: arrival and take any jump (the clock and jump checks have tests of their own, with
#: make_node(text, legacy=False)).
LEGACY_LIMITS = ("  state_clock_shared: false\n  jump_position: 1000\n  jump_angle: 6.28\n"
                 "  setpoint_speed: .inf\n  setpoint_turn_rate: .inf\n")


def make_node(text="", legacy=True):
    if legacy:
        text = text.replace("limits:\n", "limits:\n" + LEGACY_LIMITS) if "limits:\n" in text \
            else text + "limits:\n" + LEGACY_LIMITS
    return _node.ControllerNode(_node.parse_controller_config(text))


_utimes = itertools.count(1)


def state_packet(eta=SIM.eta0, nu=np.zeros(6), utime=None, alpha=0.0):
    """A state; by default each one newer than the last (the node rejects replays)."""
    utime = next(_utimes) if utime is None else utime
    return _node.encode_vehicle_state(utime, np.asarray(eta, float), np.asarray(nu, float), alpha)


def setpoint_packet(eta_d=SIM.eta_d, utime=1):
    return _node.encode_setpoint(utime, np.asarray(eta_d, float))


def tick(node, now):
    return msgs.thrust_command_t.decode(node.tick(now))


def status(node, now):
    return msgs.controller_status_t.decode(node.status(now))


def test_no_thrust_until_both_a_state_and_a_set_point():
    node = make_node()
    cmd = tick(node, 0)
    assert list(cmd.thrust) == [0.0] * 4
    s = status(node, 0)
    assert s.mode == Status.MODE_WAITING and not s.active
    assert s.faults & Status.FAULT_NO_STATE and s.faults & Status.FAULT_NO_SETPOINT
    node.on_state_packet(state_packet(), 5 * MS)
    assert list(tick(node, 10 * MS).thrust) == [0.0] * 4
    assert status(node, 10 * MS).faults & Status.FAULT_NO_SETPOINT
    node.on_setpoint_packet(setpoint_packet(), 15 * MS)
    node.on_state_packet(state_packet(eta=[0.0, 0, 0.25, 0, 0, 0], utime=77), 18 * MS)
    cmd = tick(node, 20 * MS)
    # Only z is off (0.25 of 0.3 m): a vertical DOF, so the first active tick starts the
    # tilt to vertical, thrust off; the command says which state it answers.
    assert cmd.tilting and cmd.configuration == msgs.thrust_command_t.CONFIGURATION_VERTICAL
    assert list(cmd.thrust) == [0.0] * 4 and cmd.state_utime == 77
    s = status(node, 20 * MS)
    assert s.mode == Status.MODE_ACTIVE and s.active and s.faults == 0
    for k in range(1, 62):  # T_tilt 0.6 s at 100 Hz; the servo then reports vertical
        now = (20 + 10 * k) * MS
        node.on_state_packet(state_packet(eta=[0.0, 0, 0.25, 0, 0, 0], utime=77 + k, alpha=math.pi / 2), now)
        cmd = tick(node, now)
    assert not cmd.tilting and body_wrench(cmd)[2] > 1.0  # down (NED +z), towards the set point


def test_thrust_is_the_switching_controllers():
    """The node runs the same SwitchingController as the simulator, limited to max_thrust."""
    # The paper's rule on both sides (the daemon's default policy is another one).
    node = make_node("controller:\n  max_thrust: 600.0\n  tilt_duration: 0.0\n  policy: paper\n")
    params = tturt.ControllerParams()
    params.tilt_duration = 0.0
    reference = tturt.SwitchingController(params, tturt.VehicleParams())
    ref_state = tturt.ControllerState()
    rng = np.random.default_rng(3)
    node.on_setpoint_packet(setpoint_packet(), 0)
    configurations = set()
    for k in range(20):
        eta = np.array(SIM.eta0) + rng.normal(scale=0.05, size=6)
        nu = rng.normal(scale=0.05, size=6)
        # An instant servo, already where this tick wants it (the tilt gate is tested below):
        # with T_tilt = 0 and the paper's rule that is the configuration the rule wants now.
        wanted = tturt.SwitchingController.wanted_configuration(
            reference.dimensionless(tturt.SwitchingController.error(eta, np.array(SIM.eta_d))))
        alpha = tturt._core.configuration_angle(wanted)
        out = reference.step(ref_state, k, eta, nu, np.array(SIM.eta_d), alpha)
        assert out.alpha_command == alpha and not out.tilt_mismatch
        node.on_state_packet(state_packet(eta, nu, alpha=alpha), k * 10 * MS)
        cmd = tick(node, k * 10 * MS + 1)
        np.testing.assert_allclose(cmd.thrust, out.thrust, rtol=1e-12, atol=1e-12)
        assert cmd.configuration == int(out.configuration)
        configurations.add(cmd.configuration)
    assert configurations == {0, 1}  # both halves of the switching controller ran


def test_thrust_is_scaled_to_the_limit_keeping_direction():
    node = make_node("controller:\n  max_thrust: 5.0\n  tilt_duration: 0.0\n")
    node.on_setpoint_packet(setpoint_packet([2.0, 0, 0, 0, 0, 0]), 0)
    node.on_state_packet(state_packet(np.zeros(6)), 0)
    cmd = np.array(tick(node, 1).thrust)
    assert np.max(np.abs(cmd)) == pytest.approx(5.0)


def test_stale_state_zeroes_thrust_from_the_next_tick_and_recovers():
    node = make_node("limits:\n  state_timeout: 0.05\ncontroller:\n  tilt_duration: 0.0\n")
    node.on_setpoint_packet(setpoint_packet([0.5, 0, 0, 0, 0, 0]), 0)
    node.on_state_packet(state_packet(np.zeros(6)), 0)
    assert any(tick(node, 10 * MS).thrust)
    assert any(tick(node, 50 * MS).thrust)          # exactly at the timeout: still fresh
    assert list(tick(node, 51 * MS).thrust) == [0.0] * 4
    s = status(node, 51 * MS)
    assert s.mode == Status.MODE_FAULT and s.faults & Status.FAULT_STATE_STALE and not s.active
    assert s.state_age == pytest.approx(0.051)
    node.on_state_packet(state_packet(np.zeros(6)), 60 * MS)  # fresh states return
    assert any(tick(node, 61 * MS).thrust)
    assert status(node, 61 * MS).mode == Status.MODE_ACTIVE


@pytest.mark.parametrize("bad, counter", [
    (dict(eta=[0, 0, math.nan, 0, 0, 0]), "rejected_states"),
    (dict(eta=[0, 0, 0, 0, 0, math.inf]), "rejected_states"),
    (dict(nu=[0, 0, 0, 0, 0, -math.inf]), "rejected_states"),
    (dict(eta=[5000.0, 0, 0, 0, 0, 0]), "rejected_states"),          # beyond max_state_distance
    (dict(eta=[0, 0, 0, 0, 1.6, 0]), "rejected_states"),             # beyond 90 deg: not a ZYX pitch
    (dict(nu=[50.0, 0, 0, 0, 0, 0]), "rejected_states"),             # beyond max_state_speed
    (dict(alpha=math.nan), "rejected_states"),
    (dict(alpha=7.0), "rejected_states"),                           # not a tilt angle
    (dict(eta=[0, 0, 0, 0, 0, 1e300]), "rejected_states"),          # heading beyond any sane winding
])
def test_bad_states_are_rejected_counted_and_never_used(bad, counter):
    node = make_node("controller:\n  tilt_duration: 0.0\n")
    node.on_setpoint_packet(setpoint_packet([0.3, 0, 0, 0, 0, 0]), 0)
    node.on_state_packet(state_packet(np.zeros(6)), 0)
    before = np.array(tick(node, 1 * MS).thrust)
    kwargs = dict(eta=np.zeros(6), nu=np.zeros(6), alpha=0.0, utime=None)
    kwargs.update(bad)
    node.on_state_packet(state_packet(**kwargs), 2 * MS)
    after = np.array(tick(node, 3 * MS).thrust)
    np.testing.assert_array_equal(after, before)  # the last good state is still the one used
    assert np.all(np.isfinite(after))
    s = status(node, 3 * MS)
    assert getattr(s, counter) == 1 and s.states_received == 1
    assert s.faults & Status.FAULT_BAD_INPUT
    assert not status(node, 4 * MS).faults & Status.FAULT_BAD_INPUT  # cleared once reported


@pytest.mark.parametrize("packet", [b"", b"\x00" * 3, b"garbage" * 20, None])
def test_garbage_packets_are_counted(packet):
    node = make_node()
    good = state_packet()
    data = good[:-5] if packet is None else packet  # None: a truncated real state
    node.on_state_packet(data, 0)
    node.on_setpoint_packet(data, 0)
    s = status(node, 0)
    assert s.rejected_packets == 2 and s.states_received == 0 and s.setpoints_received == 0
    assert list(tick(node, 1).thrust) == [0.0] * 4


@pytest.mark.parametrize("eta_d", [
    [50.0, 0, 0.3, 0, 0, 0],     # outside the workspace box
    [0, 0, -5.0, 0, 0, 0],       # above the surface limit
    [0, 0, 0.3, 1.2, 0, 0],      # roll beyond max_setpoint_tilt
    [0, 0, 0.3, 0, 0, math.nan],
])
def test_set_points_outside_the_workspace_are_rejected(eta_d):
    node = make_node()
    node.on_setpoint_packet(setpoint_packet([0, 0, 0.3, 0, 0, 0]), 0)
    node.on_setpoint_packet(setpoint_packet(eta_d), 1)
    s = status(node, 2)
    assert s.rejected_setpoints == 1 and s.setpoints_received == 1


def test_tilt_ticks_follow_the_rate():
    node = make_node("loop:\n  rate: 200.0\ncontroller:\n  tilt_duration: 0.3\n  policy: paper\n")
    node.on_setpoint_packet(setpoint_packet([0, 0, 0.5, 0, 0, 0]), 0)  # z error: vertical wanted
    node.on_state_packet(state_packet(np.zeros(6)), 0)
    commands = [tick(node, k * 5 * MS) for k in range(70)]
    tilting = [c.tilting for c in commands]
    assert tilting[0] and commands[0].configuration == 1
    assert commands[0].alpha_command == pytest.approx(math.pi / 2)
    assert sum(tilting[:61]) == 60 and not tilting[60]  # 0.3 s at 200 Hz = 60 ticks
    assert all(f == 0.0 for c in commands[:60] for f in c.thrust)


def test_status_rate_and_timing_statistics():
    node = make_node("loop:\n  rate: 100.0\n  status_rate: 10.0\n")
    due = []
    for k in range(100):
        node.tick(k * 10 * MS)
        node.record_timing(float(k % 10), 2.0, 1 if k == 50 else 0)
        due.append(node.status_due())
    assert sum(due) == 10 and due[0]
    s = status(node, 1000 * MS)
    assert s.ticks == 100 and s.deadline_misses == 1
    assert s.period_error_max_us == pytest.approx(9.0)
    assert 4.0 <= s.period_error_p50_us <= 6.0 and 9.0 <= s.period_error_p99_us <= 10.0
    assert s.compute_p50_us == pytest.approx(2.0, abs=0.05)
    assert s.faults & Status.FAULT_DEADLINE_MISS


def test_stop_command_is_all_zero():
    node = make_node("controller:\n  tilt_duration: 0.0\n")
    node.on_setpoint_packet(setpoint_packet([0.3, 0, 0, 0, 0, 0]), 0)
    node.on_state_packet(state_packet(np.zeros(6)), 0)
    assert any(tick(node, 1).thrust)
    stop = msgs.thrust_command_t.decode(node.stop_command(2))
    assert list(stop.thrust) == [0.0] * 4
    assert status(node, 2).mode == Status.MODE_STOPPED
    assert list(tick(node, 3).thrust) == [0.0] * 4  # and it stays stopped


def test_a_replayed_state_does_not_keep_the_controller_fresh():
    node = make_node("limits:\n  state_timeout: 0.05\ncontroller:\n  tilt_duration: 0.0\n")
    node.on_setpoint_packet(setpoint_packet([0.5, 0, 0, 0, 0, 0]), 0)
    frozen = state_packet(np.zeros(6), utime=1000)
    node.on_state_packet(frozen, 0)
    for k in range(1, 10):  # the same message again and again: a frozen navigation filter
        node.on_state_packet(frozen, k * 10 * MS)
    assert list(tick(node, 100 * MS).thrust) == [0.0] * 4
    s = status(node, 100 * MS)
    assert s.faults & Status.FAULT_STATE_STALE and s.duplicate_states == 9 and s.rejected_states == 0


def test_no_thrust_until_the_servo_has_arrived():
    node = make_node("controller:\n  tilt_duration: 0.0\n")
    node.on_setpoint_packet(setpoint_packet([0.5, 0, 0, 0, 0, 0]), 0)  # x error: horizontal
    node.on_state_packet(state_packet(np.zeros(6), alpha=math.pi / 2), 0)  # thrusters still vertical
    cmd = tick(node, 1)
    assert cmd.configuration == 0 and cmd.alpha_command == 0.0
    assert list(cmd.thrust) == [0.0] * 4
    assert status(node, 1).faults & Status.FAULT_TILT_MISMATCH
    node.on_state_packet(state_packet(np.zeros(6), alpha=math.radians(4.0)), 2)  # within 5 deg
    assert any(tick(node, 3).thrust)
    assert not status(node, 3).faults & Status.FAULT_TILT_MISMATCH


def test_a_source_whose_clock_stepped_back_is_taken_again_once_stale():
    node = make_node("limits:\n  state_timeout: 0.05\ncontroller:\n  tilt_duration: 0.0\n")
    node.on_setpoint_packet(setpoint_packet([0.5, 0, 0, 0, 0, 0]), 0)
    node.on_state_packet(state_packet(np.zeros(6), utime=10_000), 0)
    node.on_state_packet(state_packet(np.zeros(6), utime=500), 10 * MS)  # older, while fresh: not used
    assert status(node, 10 * MS).reordered_states == 1
    node.on_state_packet(state_packet(np.zeros(6), utime=10_000), 80 * MS)  # stale now, same utime: not used
    assert status(node, 80 * MS).duplicate_states == 1
    node.on_state_packet(state_packet(np.zeros(6), utime=600), 90 * MS)  # stale, a restarted clock: taken
    s = status(node, 90 * MS)
    assert s.rejected_states == 0 and s.states_received == 2
    assert any(tick(node, 91 * MS).thrust)


# --- freshness and plausibility on the shared monotonic clock (issue 9) -------------

def shared_node(text="controller:\n  tilt_duration: 0.0\n"):
    """A node with the defaults: utime is the controller's own monotonic clock."""
    node = make_node(text, legacy=False)
    node.on_setpoint_packet(setpoint_packet([0.5, 0, 0, 0, 0, 0]), 0)
    return node


def test_duplicates_and_reordered_states_are_counted_apart_from_bad_input():
    node = shared_node()
    node.on_state_packet(state_packet(np.zeros(6), utime=1000 * MS), 1000 * MS)
    node.on_state_packet(state_packet(np.zeros(6), utime=1000 * MS), 1001 * MS)  # the datagram again
    node.on_state_packet(state_packet(np.zeros(6), utime=990 * MS), 1002 * MS)  # an older one, late
    s = status(node, 1003 * MS)
    assert (s.duplicate_states, s.reordered_states, s.rejected_states, s.states_received) == (1, 1, 0, 1)
    assert not s.faults & Status.FAULT_BAD_INPUT  # harmless: not a fault


def test_the_measurements_age_decides_staleness_and_delay_is_flagged():
    node = shared_node()
    # Arrives now, but was measured 150 ms ago: older than the 100 ms timeout.
    node.on_state_packet(state_packet(np.zeros(6), utime=850 * MS), 1000 * MS)
    assert list(tick(node, 1001 * MS).thrust) == [0.0] * 4
    s = status(node, 1001 * MS)
    assert s.faults & Status.FAULT_STATE_DELAYED and s.faults & Status.FAULT_STATE_STALE
    assert s.mode == Status.MODE_FAULT and abs(s.state_delay - 0.15) < 1e-9
    node.on_state_packet(state_packet(np.zeros(6), utime=1000 * MS), 1010 * MS)  # 10 ms old: fine
    assert any(tick(node, 1011 * MS).thrust)
    assert not status(node, 1011 * MS).faults & (Status.FAULT_STATE_DELAYED | Status.FAULT_STATE_STALE)


def test_a_state_stamped_in_the_future_never_locks_out_the_true_source():
    """Before: one state stamped INT64_MAX was taken, and every true state after it was
    refused as older until it went stale."""
    node = shared_node()
    node.on_state_packet(state_packet(np.zeros(6), utime=1000 * MS), 1000 * MS)
    node.on_state_packet(state_packet(np.zeros(6), utime=2**63 - 1), 1001 * MS)
    node.on_state_packet(state_packet(np.zeros(6), utime=1002 * MS), 1002 * MS)
    s = status(node, 1003 * MS)
    assert s.rejected_states == 1 and s.states_received == 2  # the next true state was taken at once
    assert any(tick(node, 1003 * MS).thrust)


def test_fuzzed_states_that_fit_the_box_are_not_obeyed():
    """Random poses within the sanity bounds, each with a fresh stamp: a pose may move only
    as far as the velocity allows, so the fuzz is refused and the true state stays."""
    rng = np.random.default_rng(5)
    node = shared_node()
    node.on_state_packet(state_packet(np.zeros(6), utime=1000 * MS), 1000 * MS)
    for k in range(1, 2001):
        now = (1000 + k) * MS // 1  # a fuzzed state every ms, stamped now
        fuzz = np.concatenate([rng.uniform(-50, 50, 3), rng.uniform(-1.4, 1.4, 3)])
        node.on_state_packet(state_packet(fuzz, nu=rng.uniform(-0.5, 0.5, 6), utime=now), now)
        if k % 10 == 0:  # the true source at 100 Hz, at rest
            node.on_state_packet(state_packet(np.zeros(6), utime=now + 1), now + 1)
    s = status(node, 3002 * MS)
    assert s.rejected_states >= 1990 and s.states_received == 201
    assert not s.faults & Status.FAULT_STATE_STALE


def test_any_roll_and_yaw_are_accepted_and_pitch_up_to_90_degrees():
    node = shared_node()
    poses = ([0, 0, 0, math.pi, 0, 0], [0, 0, 0, -2.0, 0, 3.0], [0, 0, 0, 0, math.radians(84), 0],
             [0, 0, 0, 0, math.radians(89), 0], [0, 0, 0, 2.5, -math.pi / 2, -1.0])
    for k, pose in enumerate(poses):
        node.on_state_packet(state_packet(pose, utime=(1000 + 200 * k) * MS), (1000 + 200 * k) * MS)
    assert status(node, 2001 * MS).states_received == 5
    node.on_state_packet(state_packet([0, 0, 0, 0, math.radians(91), 0], utime=2200 * MS), 2200 * MS)
    assert status(node, 2201 * MS).rejected_states == 1  # not a ZYX pitch at all


def body_wrench(command):
    """B(alpha_command) f: what the thrusters exert, from the independent NumPy model."""
    import reference_model as ref

    return ref.thrust_matrix(command.alpha_command) @ np.array(command.thrust)


def test_near_pitch_90_only_pitch_is_controlled_back_towards_level_after_a_tilt_to_vertical():
    node = make_node(legacy=False)  # T_tilt 0.6 s
    node.on_setpoint_packet(setpoint_packet(), 0)
    pose = np.array([0.0, 0.0, 1.0, 0.3, math.radians(88), -0.4])  # roll and yaw: whatever the filter says
    nu = np.array([0, 0, 0, 0, 0.05, 0])
    commands = []
    for k in range(100):  # 1 s at 100 Hz; T_tilt 0.6 s
        now = (1000 + 10 * k) * MS
        alpha = 0.0 if k < 61 else math.pi / 2  # the servo arrives when the tilt ends
        node.on_state_packet(state_packet(pose, nu=nu, utime=now, alpha=alpha), now)
        commands.append(tick(node, now))
    s = status(node, 2000 * MS)
    assert s.faults & Status.FAULT_PITCH_RECOVERY and s.rejected_states == 0 and s.active
    assert s.configuration == msgs.thrust_command_t.CONFIGURATION_VERTICAL
    assert all(c.tilting and not any(c.thrust) for c in commands[:60])  # thrust off while tilting
    for c in commands[61:]:
        wrench = body_wrench(c)
        assert wrench[4] < -10.0  # nose down: towards level
        assert np.allclose(np.delete(wrench, 4), 0.0, atol=1e-9)  # nothing but the pitch moment
        assert max(abs(f) for f in c.thrust) <= 60.0


@pytest.mark.slow
def test_from_pitch_89_the_closed_loop_recovers_and_then_holds_the_set_point():
    """The node against the independent NumPy model (pure pitch motion is regular at any
    pitch: phi = r = 0), from 89 deg nose up at rest, thrusters horizontal."""
    import reference_model as ref

    node = make_node(legacy=False)
    eta = np.array([0.0, 0.0, 1.0, 0.0, math.radians(89), 0.0])
    nu, alpha, command = np.zeros(6), 0.0, None
    node.on_setpoint_packet(setpoint_packet(np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])), 0)
    dt, rate = 0.002, math.pi / 2 / 0.6  # the servo: T_tilt for 90 deg
    recovered_at, pitch = None, []
    for step in range(15_000):  # 30 s of RK4 at 2 ms, the node at 100 Hz
        t_us = 1_000_000 + step * 2000
        if step % 5 == 0:
            node.on_state_packet(_node.encode_vehicle_state(t_us, eta, nu, alpha), t_us)
            command = msgs.thrust_command_t.decode(node.tick(t_us))
            if recovered_at is None and not status(node, t_us).faults & Status.FAULT_PITCH_RECOVERY:
                recovered_at = step * dt
        alpha += float(np.clip(command.alpha_command - alpha, -rate * dt, rate * dt))
        tau = ref.thrust_matrix(alpha) @ np.array(command.thrust)

        def f(x):
            return np.concatenate([ref.jacobian(x[:6]) @ x[6:], ref.nu_dot(x[:6], x[6:], tau)])

        x = np.concatenate([eta, nu])  # RK4
        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        eta, nu = x[:6], x[6:]
        pitch.append(math.degrees(eta[4]))
    s = status(node, 31_000_000)
    assert recovered_at is not None and recovered_at < 10.0, recovered_at  # under 80 deg within 10 s
    assert s.rejected_states == 0 and s.active
    assert max(abs(p) for p in pitch[-2500:]) < 2.0  # then the switching controller holds level
    assert abs(eta[2] - 1.0) < 0.1


def test_the_output_stages_limit_is_the_vehicles_rating_unless_the_file_sets_one():
    """A vehicle rated 30 N is not driven at TTURT's 60 N by default (it was, before)."""
    rated = "vehicle:\n  thrusters:\n    max_thrust: 30\n"
    assert _node.parse_controller_config(rated).controller.max_thrust == 30.0
    assert _node.parse_controller_config(rated + "controller:\n  max_thrust: 40\n").controller.max_thrust == 40.0
    assert _node.parse_controller_config("").controller.max_thrust == 60.0  # TTURT's rating


def test_published_rollouts_are_each_finished_evaluation_from_its_measured_state_and_change_nothing():
    """debug.publish_rollouts: one rollouts_t per finished predictive evaluation, numbered,
    each path starting at the pose of the state it rolled forward from, the verdict its
    costs'; a node without it publishes none and commands the same thrust, tick for tick."""
    text = "controller:\n  tilt_duration: 2.5\nlimits:\n  setpoint_speed: .inf\n  setpoint_turn_rate: .inf\n"
    publishing = make_node(text + "debug:\n  publish_rollouts: true\n", legacy=False)
    quiet = make_node(text, legacy=False)
    plant = tturt.PlantParams()
    plant.servo.tilt_duration = 2.5
    sim = _node.SimNode(_node.make_sim_config(plant, np.array(SIM.eta0)))
    for node in (publishing, quiet):
        node.on_setpoint_packet(setpoint_packet(), 0)
    poses, published = {}, []
    for step in range(20_000):  # 20 s of physics at 1 kHz, states at 100 Hz
        now = step * MS
        for packet in sim.sample(now):
            state = msgs.vehicle_state_t.decode(packet)
            poses[state.utime] = np.array(state.eta)
            commands = []
            for node in (publishing, quiet):
                node.on_state_packet(packet, now)
                commands.append(node.tick(now))
            assert commands[0] == commands[1], now
            assert quiet.finished_rollouts() is None
            if (data := publishing.finished_rollouts()) is not None:
                published.append(msgs.rollouts_t.decode(data))
            sim.on_thrust_packet(commands[0])
        sim.advance()
    assert len(published) >= 2, len(published)
    assert [r.evaluation for r in published] == list(range(1, len(published) + 1))
    for r in published:
        for path, n in ((r.switch_now_path, r.n_switch_now), (r.stay_path, r.n_stay)):
            assert n == len(path) and n % 3 == 0 and 3 <= n <= 3 * 101
            assert np.array_equal(np.array(path[:3]), poses[r.state_utime][:3])  # from the measured pose
        assert r.switch_now == (r.switch_now_cost < r.stay_cost) and r.every >= 1
        assert r.utime >= r.state_utime


def test_publishing_rollouts_needs_the_predictive_policy():
    with pytest.raises(ValueError, match=r"debug\.publish_rollouts: only the predictive policy has rollouts; "
                                         r"this controller's policy is rate-gate"):
        _node.parse_controller_config("controller:\n  policy:\n    name: rate-gate\ndebug:\n  publish_rollouts: true\n")


def test_publishing_rollouts_is_refused_for_continuous_tilts_servo_planner():
    text = "controller:\n  continuous_tilt: true\n  policy:\n    name: predictive\n"
    assert _node.parse_controller_config(text).controller.continuous_tilt  # the planner itself runs in the daemon
    with pytest.raises(ValueError, match=r"debug\.publish_rollouts: continuous tilt's servo planner has no rollouts"):
        _node.parse_controller_config(text + "debug:\n  publish_rollouts: true\n")


# --- the plant's id and parameters ------------------------------------------------------

def stated_state(source=0, vehicle_digest=0, servo_digest=0, utime=None):
    utime = next(_utimes) if utime is None else utime
    return _node.encode_vehicle_state(utime, np.asarray(SIM.eta0, float), np.zeros(6), 0.0, source, vehicle_digest,
                                      servo_digest)


def test_the_digests_name_the_parameters_and_nothing_else():
    vehicle = tturt.VehicleParams()
    digest = _node.vehicle_digest(vehicle)
    assert 0 < digest < 2**63 and digest == _node.vehicle_digest(tturt.VehicleParams())
    vehicle.mass = vehicle.mass * 1.0000001  # any field, by any amount
    assert _node.vehicle_digest(vehicle) != digest
    assert len({_node.servo_digest(t) for t in (0.6, 0.6000001, 1.5, 0.0)}) == 4
    assert _node.servo_digest(0.6) == _node.servo_digest(0.6)
    params = tturt.ControllerParams()
    before = _node.controller_digest(params)
    params.tilt_duration = 1.5
    assert _node.controller_digest(params) != before


def test_the_status_publishes_the_controllers_digests():
    node = make_node("controller:\n  tilt_duration: 0.9\n")
    config = _node.parse_controller_config("controller:\n  tilt_duration: 0.9\n")
    s = status(node, 0)
    assert (s.vehicle_digest, s.servo_digest, s.controller_digest) == (
        _node.vehicle_digest(config.model), _node.servo_digest(0.9), _node.controller_digest(config.controller))
    assert (node.vehicle_digest, node.servo_digest) == (s.vehicle_digest, s.servo_digest)


@pytest.mark.parametrize("which", ["vehicle", "servo"])
def test_a_state_of_another_vehicle_or_servo_is_refused_with_a_fault(which):
    node = make_node()
    node.on_setpoint_packet(setpoint_packet(), 0)
    ours = {"vehicle_digest": node.vehicle_digest, "servo_digest": node.servo_digest}
    theirs = dict(ours, **{f"{which}_digest": _node.servo_digest(1.5) if which == "servo" else 12345})
    node.on_state_packet(stated_state(**theirs), 10 * MS)
    command, s = tick(node, 10 * MS), status(node, 10 * MS)
    assert s.mismatched_states == 1 and s.states_received == 0 and not s.active and not any(command.thrust)
    assert s.faults & Status.FAULT_PARAMS_MISMATCH and s.faults & Status.FAULT_NO_STATE
    assert ("the plant's vehicle" if which == "vehicle" else "the plant's tilt duration") in node.mismatch
    assert f"({ours[which + '_digest']:016x})" in node.mismatch  # this controller's, to compare
    # the fault says "since the last status"; the plant's own parameters are taken at once
    node.on_state_packet(stated_state(**ours), 20 * MS)
    command, s = tick(node, 20 * MS), status(node, 20 * MS)
    assert s.states_received == 1 and s.active and any(command.thrust)
    assert not s.faults & Status.FAULT_PARAMS_MISMATCH and s.mismatched_states == 1


def test_a_state_that_states_no_digest_is_taken():
    """A navigation filter knows no digests: 0 is 'not stated', never a mismatch."""
    node = make_node()
    node.on_state_packet(stated_state(), 0)
    assert status(node, 0).states_received == 1 and node.mismatched_states == 0


def test_paired_with_a_plant_the_controller_takes_only_its_states():
    node = make_node()
    node.on_state_packet(stated_state(source=5), 0)  # unpaired: any source
    node.pair_with_plant(7)
    node.on_state_packet(stated_state(source=5), 10 * MS)
    node.on_state_packet(stated_state(source=0), 10 * MS)
    s = status(node, 10 * MS)
    assert (s.foreign_states, s.states_received, s.rejected_states) == (2, 1, 0)
    node.on_state_packet(stated_state(source=7), 20 * MS)
    assert status(node, 20 * MS).states_received == 2 and node.foreign_states == 2


def test_tturt_sims_states_state_its_id_and_parameters():
    plant = tturt.PlantParams()
    plant.servo.tilt_duration = 1.5
    sim = _node.SimNode(_node.make_sim_config(plant, np.array(SIM.eta0)), 42)
    [packet] = sim.sample(0)
    state = msgs.vehicle_state_t.decode(packet)
    assert (state.source, state.vehicle_digest, state.servo_digest) == (
        42, _node.vehicle_digest(plant.vehicle), _node.servo_digest(1.5))
    # a 0.6 s controller refuses them; a 1.5 s one takes them
    for tilt, taken in ((0.6, 0), (1.5, 1)):
        node = make_node(f"controller:\n  tilt_duration: {tilt}\n")
        node.on_state_packet(packet, 0)
        assert status(node, 0).states_received == taken
