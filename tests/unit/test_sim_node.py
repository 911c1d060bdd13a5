"""tturt-sim's logic in-process, and both daemons' logic closed in a loop without
sockets: it must be the very simulator `tturt.simulate` runs."""
import math

import numpy as np
import pytest

import tturt
from tturt import _node, msgs

SIM = tturt.SCENARIOS["simulation"]
MS = 1000


def plant(tilt_duration=0.6):
    params = tturt.PlantParams()
    params.servo.tilt_duration = tilt_duration
    return params


def thrust_packet(thrust, alpha=0.0, configuration=tturt.Configuration.HORIZONTAL):
    return _node.encode_thrust_command(0, 0, np.asarray(thrust, float), alpha, configuration, False)


def test_the_nodes_in_a_loop_are_tturt_simulate():
    tilt, t_end = 0.6, 20.0
    controller = _node.ControllerNode(_node.parse_controller_config(
        f"controller:\n  max_thrust: 600\n  tilt_duration: {tilt}\n  policy: paper\n"
        "limits:\n  setpoint_speed: .inf\n  setpoint_turn_rate: .inf\n"))
    sim = _node.SimNode(_node.make_sim_config(plant(tilt), np.array(SIM.eta0)))
    controller.on_setpoint_packet(_node.encode_setpoint(0, np.array(SIM.eta_d)), 0)
    etas, thrusts = [], []
    for k in range(int(round(t_end / 0.01))):
        now = k * 10 * MS
        [state] = sim.sample(now)
        controller.on_state_packet(state, now)
        command = controller.tick(now)
        sim.on_thrust_packet(command)
        etas.append(msgs.vehicle_state_t.decode(state).eta)
        thrusts.append(msgs.thrust_command_t.decode(command).thrust)
        for _ in range(10):
            sim.advance()
    reference = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=tilt, t_end=t_end)
    np.testing.assert_allclose(np.array(etas), reference.eta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array(thrusts), reference.thrust, rtol=0, atol=1e-9)


def test_states_at_the_sensor_rate_with_delay():
    sim = _node.SimNode(_node.make_sim_config(plant(), np.zeros(6), sensor_rate=50.0, sensor_delay=0.03))
    released = []
    for step in range(200):
        for data in sim.sample(step * MS):
            released.append((step, msgs.vehicle_state_t.decode(data).utime))
        sim.advance()
    # Sampled every 20 steps, each released 30 steps later, stamped when it was taken.
    assert [s for s, _ in released] == [30 + 20 * i for i in range(len(released))]
    assert [u for _, u in released] == [20 * MS * i for i in range(len(released))]


def test_noise_is_seeded_and_only_on_the_messages():
    def first_states(seed):
        sim = _node.SimNode(_node.make_sim_config(plant(), np.zeros(6), eta_std=np.full(6, 0.01),
                                                  nu_std=np.full(6, 0.001), seed=seed))
        out = []
        for step in range(50):
            out += [msgs.vehicle_state_t.decode(d).eta for d in sim.sample(step * MS)]
            sim.advance()
        return np.array(out), sim.eta

    a, true_a = first_states(1)
    b, _ = first_states(1)
    c, _ = first_states(2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.std(a) > 0.005
    np.testing.assert_array_equal(true_a, np.zeros(6))  # at rest, no thrust: the plant never moved


def test_thrust_stops_when_commands_stop():
    sim = _node.SimNode(_node.make_sim_config(plant(), np.zeros(6), command_timeout=0.2))
    sim.on_thrust_packet(thrust_packet([10.0, 10.0, 10.0, 10.0]))  # pure surge at alpha = 0
    for _ in range(1000):
        sim.advance()
    u_after_timeout = sim.nu[0]
    assert sim.eta[0] > 0.0
    # Pushed for 0.2 s only: from then on the surge speed only decays under damping.
    speeds = []
    for _ in range(200):
        sim.advance()
        speeds.append(sim.nu[0])
    assert speeds[-1] < u_after_timeout and all(np.diff(speeds) <= 0)


def test_bad_thrust_packets_are_counted_and_ignored():
    sim = _node.SimNode(_node.make_sim_config(plant(), np.zeros(6)))
    sim.on_thrust_packet(b"garbage")
    sim.on_thrust_packet(thrust_packet([math.nan, 0, 0, 0]))
    sim.on_thrust_packet(thrust_packet([1, 0, 0, 0], alpha=3.0))  # not a tilt angle
    sim.on_thrust_packet(_node.encode_setpoint(0, np.zeros(6)))
    for _ in range(100):
        sim.advance()
    assert sim.rejected_packets == 4 and sim.commands_received == 0
    np.testing.assert_array_equal(sim.eta, np.zeros(6))


def test_sim_config_errors_name_the_field():
    with pytest.raises(ValueError, match="sensor_rate"):
        _node.make_sim_config(plant(), np.zeros(6), sensor_rate=300.0)  # 3.33 steps
    with pytest.raises(ValueError, match="eta0"):
        _node.make_sim_config(plant(), np.array([0, 0, 0, 0, math.nan, 0.0]))
    with pytest.raises(ValueError, match="sensor_delay"):
        _node.make_sim_config(plant(), np.zeros(6), sensor_delay=-1.0)


@pytest.mark.parametrize("roll_deg", [90, 120, 180])
def test_the_daemons_right_the_vehicle_from_any_roll(roll_deg):
    """Before, states beyond 85 deg of roll were refused and no thrust was ever
    commanded; the Euler singularity is at 90 deg of pitch only. The daemons' logic in a
    loop on the shared clock (the defaults: age by utime, jump checks on) rights it, and
    so does tturt.simulate."""
    eta0 = [0.0, 0.0, 0.3, math.radians(roll_deg), 0.0, 0.0]
    eta_d = [0.0, 0.0, 0.3, 0.0, 0.0, 0.0]
    controller = _node.ControllerNode(_node.parse_controller_config("controller:\n  policy: paper\n"))
    sim = _node.SimNode(_node.make_sim_config(plant(), np.array(eta0)))
    controller.on_setpoint_packet(_node.encode_setpoint(0, np.array(eta_d)), 0)
    for k in range(4000):  # 40 s
        now = k * 10 * MS
        [state] = sim.sample(now)
        controller.on_state_packet(state, now)
        sim.on_thrust_packet(controller.tick(now))
        for _ in range(10):
            sim.advance()
    status = msgs.controller_status_t.decode(controller.status(40_000 * MS))
    assert status.rejected_states == 0 and status.states_received == 4000
    assert max(abs(tturt._core.wrap_angle(a)) for a in sim.eta[3:]) < math.radians(2.0), sim.eta
    assert tturt.simulate(eta0, eta_d, max_thrust=60.0, t_end=40.0).converged


# --- sensor noise: one implementation (the core's NoiseSource) --------------------------

def _loop_with_noise(eta_std, nu_std, seed, t_end=10.0, tilt=0.6):
    """The nodes in a loop, tturt-sim's states noisy: the true states and the commands."""
    controller = _node.ControllerNode(_node.parse_controller_config(
        f"controller:\n  max_thrust: 600\n  tilt_duration: {tilt}\n  policy: paper\n"
        "limits:\n  setpoint_speed: .inf\n  setpoint_turn_rate: .inf\n"))
    sim = _node.SimNode(_node.make_sim_config(plant(tilt), np.array(SIM.eta0), eta_std=np.asarray(eta_std, float),
                                              nu_std=np.asarray(nu_std, float), seed=seed))
    controller.on_setpoint_packet(_node.encode_setpoint(0, np.array(SIM.eta_d)), 0)
    true, measured, thrusts = [], [], []
    for k in range(int(round(t_end / 0.01))):
        now = k * 10 * MS
        true.append(sim.eta)
        [state] = sim.sample(now)
        measured.append(msgs.vehicle_state_t.decode(state).eta)
        controller.on_state_packet(state, now)
        command = controller.tick(now)
        sim.on_thrust_packet(command)
        thrusts.append(msgs.thrust_command_t.decode(command).thrust)
        for _ in range(10):
            sim.advance()
    status = msgs.controller_status_t.decode(controller.status(int(t_end * 1e6)))
    assert status.rejected_states == 0  # noise within what the controller accepts
    return np.array(true), np.array(measured), np.array(thrusts)


ETA_STD = [0.003, 0.003, 0.003, 0.005, 0.005, 0.005]
NU_STD = [0.002, 0.002, 0.002, 0.004, 0.004, 0.004]


@pytest.mark.parametrize("eta_std, nu_std", [(ETA_STD, [0.0] * 6), (ETA_STD, NU_STD), ([0.0] * 6, NU_STD),
                                             ([0.003, 0, 0.003, 0, 0.005, 0], [0, 0.002, 0, 0.004, 0, 0])])
def test_one_seed_gives_the_same_noise_in_simulate_and_in_the_daemons(eta_std, nu_std):
    """Sensor noise was coded twice, with draws in another order (tturt-sim drew only for
    the components with noise): one seed gave other noise in simulate and in the SIL. Now
    both call the core's NoiseSource: the closed loops are the same to 1e-12, so the
    controller saw the same measurements at every tick."""
    true, _, thrusts = _loop_with_noise(eta_std, nu_std, seed=11)
    reference = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.6, t_end=10.0, eta_noise_std=eta_std,
                               nu_noise_std=nu_std, seed=11)
    np.testing.assert_allclose(true, reference.eta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(thrusts, reference.thrust, rtol=0, atol=1e-9)
    noiseless = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.6, t_end=10.0)
    assert np.abs(noiseless.thrust - reference.thrust).max() > 1e-3  # the noise reached the controller


def test_each_components_noise_is_its_own_draw_whatever_the_others():
    """Twelve draws per measurement in a fixed order (eta_0, nu_0, ..., eta_5, nu_5), a
    zero std adding nothing: the noise on eta does not depend on whether nu is noisy."""
    def at_rest(eta_std, nu_std):
        sim = _node.SimNode(_node.make_sim_config(plant(), np.zeros(6), eta_std=np.asarray(eta_std, float),
                                                  nu_std=np.asarray(nu_std, float), seed=3))
        out = []
        for step in range(200):
            out += [msgs.vehicle_state_t.decode(d) for d in sim.sample(step * MS)]
            sim.advance()
        return np.array([m.eta for m in out]), np.array([m.nu for m in out])

    eta_only, _ = at_rest(ETA_STD, [0.0] * 6)
    both_eta, both_nu = at_rest(ETA_STD, NU_STD)
    _, nu_only = at_rest([0.0] * 6, NU_STD)
    np.testing.assert_array_equal(eta_only, both_eta)
    np.testing.assert_array_equal(nu_only, both_nu)
    assert np.all(both_eta != 0.0) and np.all(both_nu != 0.0)
