"""tturt-controller's switching policies: the [controller] switching_policy, tilt_control
and failed_thrusters keys, the [policy] table (checked against the core's registry),
--print-config round trips, --switching-policy, and the predictive policy closed in a loop
in-process (ControllerNode + SimNode: no sockets, no sleeping)."""
import math
import subprocess
import tomllib

import numpy as np
import pytest

import tturt
from tturt import _node, msgs
from tturt.daemons import executable
from tturt.simulation import CONVERGENCE_WINDOW, SWITCHING_POLICIES, dimensionless_errors

SIM = tturt.SCENARIOS["simulation"]
POLICIES = SWITCHING_POLICIES  # the registry: names, options, defaults
MS = 1000  # us


def parse(text, source="my.toml", **kwargs):
    return _node.parse_controller_config(text, source, **kwargs)


def defaults(policy):
    return {o["name"]: o["default"] for o in POLICIES[policy]["options"]}


def config_error(text, **kwargs):
    with pytest.raises(ValueError) as info:
        parse(text, **kwargs)
    return str(info.value)


# --- the new keys ----------------------------------------------------------------

def test_the_daemon_defaults_to_the_predictive_policy_while_the_core_keeps_the_papers():
    config = _node.default_controller_config()
    assert config.switching_policy == "predictive"
    assert not config.tilt_control and config.failed_thrusters == []
    assert config.spread_ticks_from_rate
    assert tturt.ControllerParams().policy.kind == tturt._core.SwitchingPolicy.PAPER
    assert tturt.simulate(SIM.eta0, SIM.eta_d, t_end=0.1).options["switching_policy"] == "paper"


@pytest.mark.parametrize("name", sorted(POLICIES))
def test_every_registry_policy_is_a_switching_policy_with_its_default_options(name):
    config = parse(f'[controller]\nswitching_policy = "{name}"\n')
    assert config.switching_policy == name
    assert config.policy_options == defaults(name)  # spread_ticks: 1 at the default 100 Hz


@pytest.mark.parametrize("policy_first", [False, True])
def test_policy_options_resolve_whichever_table_comes_first(policy_first):
    controller = '[controller]\nswitching_policy = "hysteresis"\n'
    policy = "[policy]\nmargin = 1.5\ndeadband = 0.1\n"
    config = parse(policy + controller if policy_first else controller + policy)
    assert config.switching_policy == "hysteresis"
    assert config.policy_options == {"deadband": 0.1, "margin": 1.5}


def test_tilt_control_and_failed_thrusters():
    config = parse("[controller]\ntilt_control = true\nfailed_thrusters = [2, 0]\n")
    assert config.tilt_control and config.failed_thrusters == [0, 2]
    assert parse("[controller]\nfailed_thrusters = []\n").failed_thrusters == []
    assert parse("[controller]\nfailed_thrusters = [\n  3,  # a comment\n  1,\n]\n").failed_thrusters == [1, 3]


@pytest.mark.parametrize("rate, spread", [(1, 1), (100, 1), (149, 1), (150, 2), (1000, 10), (2000, 20)])
def test_predictive_spread_ticks_follows_the_rate_unless_set(rate, spread):
    config = parse(f"[loop]\nrate = {rate}\n")
    assert config.spread_ticks_from_rate and config.policy_options["spread_ticks"] == spread
    config = parse(f"[loop]\nrate = {rate}\n[policy]\nspread_ticks = 7\n")
    assert not config.spread_ticks_from_rate and config.policy_options["spread_ticks"] == 7


def rollout_ticks_per_tick(config):
    """Rollout ticks the predictive policy runs in one control tick (as the core counts them)."""
    o = config.policy_options
    per_evaluation = 2 * max(1, math.ceil((config.tilt_duration + o["horizon"]) / o["rollout_step"] - 1e-9))
    return math.ceil(per_evaluation / o["spread_ticks"])


@pytest.mark.parametrize("rate", [1, 100, 150, 1000, 2000])
@pytest.mark.parametrize("tilt", [0.0, 0.6, 2.0, 3.5, 9.5, 12.0, 60.0])
def test_the_spread_keeps_every_ticks_rollouts_within_the_budget(rate, tilt):
    """Never a late tick: at most 250,000 rollout ticks per second of control period (25 %
    of it at 1 us each; about 0.4 us measured). The rate / 100 rule holds wherever it fits:
    up to 9.5 s tilts with the default horizon; beyond, the spread grows."""
    config = parse(f"[loop]\nrate = {rate}\n[controller]\ntilt_duration = {tilt}\n")
    budget = max(1, math.floor(250000 / rate))
    assert rollout_ticks_per_tick(config) <= budget
    spread = config.policy_options["spread_ticks"]
    assert spread >= max(1, round(rate / 100))
    if tilt <= 9.5:
        assert spread == max(1, round(rate / 100))


def test_a_spread_too_small_for_the_budget_is_refused():
    message = config_error("[loop]\nrate = 1000\n[controller]\ntilt_duration = 2.0\n[policy]\nspread_ticks = 3\n")
    assert message.startswith("my.toml:6: policy.spread_ticks: one predictive evaluation is 1000 rollout ticks")
    assert "set it >= 4" in message
    assert parse("[loop]\nrate = 1000\n[controller]\ntilt_duration = 2.0\n[policy]\nspread_ticks = 4\n")


@pytest.mark.parametrize("text, message", [
    # unknown policy: the registry's names
    ('[controller]\nswitching_policy = "mpc"\n',
     'my.toml:2: controller.switching_policy: must be one of "paper", "hysteresis", "dwell", "rate-gate", '
     '"predictive", got "mpc"'),
    ("[controller]\nswitching_policy = 1\n", "my.toml:2: controller.switching_policy: expected one of"),
    # an option of another policy, wherever the policy is chosen
    ('[controller]\nswitching_policy = "hysteresis"\n\n[policy]\ngate = 0.1\n',
     "my.toml:5: policy.gate: is not an option of policy 'hysteresis'; its options: deadband, margin"),
    ('[policy]\ndeadband = 0.2\ngate = 0.1\n[controller]\nswitching_policy = "hysteresis"\n',
     "my.toml:3: policy.gate: is not an option of policy 'hysteresis'"),
    ('[controller]\nswitching_policy = "paper"\n[policy]\ndeadband = 0.2\n',
     "my.toml:4: policy.deadband: is not an option of policy 'paper' (it has none)"),
    ("[policy]\nhorizon_s = 2\n", "my.toml:2: policy.horizon_s: is not an option of policy 'predictive'"),
    # out of range or not a number
    ("[policy]\ngate = -0.1\n", "my.toml:2: policy.gate: must be > 0 for policy 'predictive', got -0.1"),
    ("[policy]\ndeadband = -1\n", "my.toml:2: policy.deadband: must be >= 0"),
    ("[policy]\ngate = nan\n", "my.toml:2: policy.gate: must be finite, got nan"),
    ("[policy]\nhorizon = -inf\n", "my.toml:2: policy.horizon: must be finite"),
    ("[policy]\nhorizon = inf\n", "my.toml:2: policy.horizon: must be finite"),
    ("[policy]\nspread_ticks = 2.5\n", "my.toml:2: policy.spread_ticks: must be a whole number"),
    ("[policy]\nspread_ticks = 0\n", "my.toml:2: policy.spread_ticks: must be a whole number"),
    ('[policy]\ngate = "0.1"\n', "my.toml:2: policy.gate: expected a number, got a string"),
    ("[policy]\ngate = [0.1]\n", "my.toml:2: policy.gate: expected a number, got an array"),
    ("[policy]\ngate = true\n", "my.toml:2: policy.gate: expected a number, got a boolean"),
    ("[policy]\ngate = 0.1\ngate = 0.2\n", "my.toml:3: duplicate key 'policy.gate' (first at line 2)"),
    ("[policy]\n[policy]\n", "my.toml:2: duplicate table [policy]"),
    ("[policy]\npolicy.gate = 1\n", "my.toml:2: dotted keys"),
    # a check across options, placed at the key's line
    ("[policy]\n\nperiod = 0.001\n", "my.toml:3: policy.period: must be >= rollout_step"),
    # failed thrusters
    ("[controller]\nfailed_thrusters = [0, 4]\n",
     "my.toml:2: controller.failed_thrusters: thruster indices are whole numbers 0..3, got 4"),
    ("[controller]\nfailed_thrusters = [-1]\n", "my.toml:2: controller.failed_thrusters: thruster indices"),
    ("[controller]\nfailed_thrusters = [1.5]\n", "my.toml:2: controller.failed_thrusters: thruster indices"),
    ("[controller]\nfailed_thrusters = [nan]\n", "my.toml:2: controller.failed_thrusters: thruster indices"),
    ("[controller]\nfailed_thrusters = [2, 2]\n", "my.toml:2: controller.failed_thrusters: thruster 2 is listed twice"),
    ("[controller]\nfailed_thrusters = 1\n", "my.toml:2: controller.failed_thrusters: expected an array"),
    ('[controller]\nfailed_thrusters = "0"\n', "my.toml:2: controller.failed_thrusters: expected an array"),
    ("[controller]\n\nfailed_thrusters = [0, 1, 2]\n",
     "my.toml:3: controller.failed_thrusters: leaves 1 working thruster(s)"),
    ("[controller]\nfailed_thrusters = [0, 1, 2, 3]\n",
     "my.toml:2: controller.failed_thrusters: leaves 0 working thruster(s)"),
    ("[controller]\ntilt_control = 1\n", "my.toml:2: controller.tilt_control: expected true or false"),
])
def test_config_errors_name_file_line_and_field(text, message):
    assert message in config_error(text)


def test_two_failed_thrusters_leave_a_controllable_pair():
    assert parse("[controller]\nfailed_thrusters = [0, 1]\n").failed_thrusters == [0, 1]


def test_an_overriding_policy_checks_the_files_options():
    text = '[controller]\nswitching_policy = "hysteresis"\n[policy]\nmargin = 1.0\n'
    assert parse(text, switching_policy="hysteresis").policy_options["margin"] == 1.0
    message = config_error(text, switching_policy="predictive")
    assert message.startswith("my.toml:4: policy.margin: is not an option of policy 'predictive'")
    assert "overridden" in message
    assert parse("[policy]\ngate = 0.3\n", switching_policy="rate-gate").policy_options == {
        "deadband": defaults("rate-gate")["deadband"], "gate": 0.3}
    assert "unknown policy 'mpc'; choose one of paper, hysteresis, dwell, rate-gate, predictive" in config_error(
        "", switching_policy="mpc")


# --- --print-config ------------------------------------------------------------------

@pytest.mark.parametrize("text", [
    '[loop]\nrate = 500\n[controller]\nswitching_policy = "hysteresis"\ntilt_control = true\n'
    "failed_thrusters = [3]\n[policy]\nmargin = 1.25\ndeadband = 0.125\n",
    '[controller]\nswitching_policy = "dwell"\n[policy]\ndwell_factor = 2\n',
    '[controller]\nswitching_policy = "rate-gate"\n[policy]\ngate = 0.05\n',
    '[controller]\nswitching_policy = "paper"\nfailed_thrusters = [0, 2]\n',
    "[loop]\nrate = 1000\n[policy]\nhorizon = 2.5\nperiod = 0.2\nstay = 0.25\nrollout_step = 0.02\n",
    "[loop]\nrate = 1000\n[policy]\nspread_ticks = 4\n",
])
def test_print_config_round_trips_the_policy_and_its_options(text):
    config = parse(text)
    printed = _node.format_controller_config(config)
    tomllib.loads(printed)  # standard TOML
    again = parse(printed, "printed.toml")
    assert _node.format_controller_config(again) == printed
    for name in ("switching_policy", "policy_options", "spread_ticks_from_rate", "tilt_control",
                 "failed_thrusters", "rate"):
        assert getattr(again, name) == getattr(config, name), name


@pytest.mark.parametrize("name", sorted(POLICIES))
def test_print_config_writes_the_chosen_policys_options_and_docs_from_the_registry(name):
    printed = _node.format_controller_config(parse(f'[loop]\nrate = 1000\n[controller]\nswitching_policy = "{name}"\n'))
    table = tomllib.loads(printed)
    assert table["controller"]["switching_policy"] == name
    options = defaults(name)
    written = table["policy"]
    if "spread_ticks" in options:  # left to follow the rate: written commented out, with why
        assert "spread_ticks" not in written
        assert "# spread_ticks = 10" in printed and "max(1, round(rate / 100))" in printed
        del options["spread_ticks"]
    assert written == options
    def flat(text):  # comment lines joined: the writer wraps them at 100 characters
        return " ".join(line[2:] for line in text.splitlines() if line.startswith("# "))

    before, after = printed.split("\n[policy]\n")
    heading = flat(before.split("\n\n")[-1])
    assert heading.startswith(f'Options of the switching policy "{name}"') and POLICIES[name]["doc"] in heading
    for option in POLICIES[name]["options"]:
        assert option["doc"] in flat(after.split("\n\n")[0])


# --- the executable: --switching-policy ------------------------------------------------

def run_controller(*args):
    return subprocess.run([str(executable("tturt-controller")), *args], capture_output=True, text=True,
                          timeout=30, stdin=subprocess.DEVNULL)


def test_switching_policy_on_the_command_line_overrides_the_file(tmp_path):
    proc = run_controller("--switching-policy", "rate-gate", "--print-config")
    assert proc.returncode == 0, proc.stderr
    assert tomllib.loads(proc.stdout)["controller"]["switching_policy"] == "rate-gate"
    path = tmp_path / "c.toml"
    path.write_text('[controller]\nswitching_policy = "dwell"\n')
    proc = run_controller("--config", str(path), "--switching-policy", "paper", "--print-config")
    assert proc.returncode == 0, proc.stderr
    assert tomllib.loads(proc.stdout)["controller"]["switching_policy"] == "paper"
    # --rate keeps the predictive evaluation spread over about 10 ms
    proc = run_controller("--rate", "2000", "--print-config")
    assert "# spread_ticks = 20" in proc.stdout


def test_a_bad_switching_policy_on_the_command_line_exits_2_listing_the_names():
    proc = run_controller("--switching-policy", "mpc", "--no-realtime")
    assert proc.returncode == 2
    first = proc.stderr.splitlines()[0]
    assert "--switching-policy" in first and "'mpc'" in first
    assert "paper, hysteresis, dwell, rate-gate, predictive" in first
    assert len(proc.stderr.splitlines()) == 1 and "--help" in first  # one line, pointing at the usage
    assert "--switching-policy NAME" in run_controller("--help").stdout


@pytest.mark.parametrize("text, override, message", [
    ('[controller]\nswitching_policy = "hysteresis"\n[policy]\nmargin = 1.0\n', "predictive",
     "c.toml:4: policy.margin: is not an option of policy 'predictive'"),
    ("[policy]\ngate = nan\n", None, "c.toml:2: policy.gate: must be finite"),
    ("[controller]\nfailed_thrusters = [1, 2, 3]\n", None, "c.toml:2: controller.failed_thrusters: leaves 1"),
])
def test_config_errors_of_the_new_keys_exit_2_with_one_line(tmp_path, text, override, message):
    path = tmp_path / "c.toml"
    path.write_text(text)
    proc = run_controller("--config", str(path), *(["--switching-policy", override] if override else []),
                          "--no-realtime")
    assert proc.returncode == 2
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and message in lines[0] and str(path) in lines[0], proc.stderr


# --- the predictive policy in closed loop, in-process ----------------------------------

def closed_loop(config_text, tilt, t_end, rate, sensor_rate):
    """ControllerNode and SimNode at `rate`, the plant stepped at 1 kHz: (etas, thrusts)."""
    controller = _node.ControllerNode(parse(config_text))
    plant = tturt.PlantParams()
    plant.servo.tilt_duration = tilt
    sim = _node.SimNode(_node.make_sim_config(plant, np.array(SIM.eta0), sensor_rate=sensor_rate))
    controller.on_setpoint_packet(_node.encode_setpoint(0, np.array(SIM.eta_d)), 0)
    steps = int(round(1000.0 / rate))
    etas, thrusts, switched = [], [], 0
    for k in range(int(round(t_end * rate))):
        now = k * steps * MS
        for state in sim.sample(now):
            controller.on_state_packet(state, now)
            etas.append(msgs.vehicle_state_t.decode(state).eta)
        command = controller.tick(now)
        sim.on_thrust_packet(command)
        thrusts.append(msgs.thrust_command_t.decode(command).thrust)
        for _ in range(steps):
            sim.advance()
    status = msgs.controller_status_t.decode(controller.status(int(t_end * 1e6)))
    return np.array(etas), np.array(thrusts), status


def test_predictive_at_1khz_with_the_default_spread_converges_with_2_s_tilts():
    text = "[loop]\nrate = 1000\n[controller]\ntilt_duration = 2.0\n"
    assert parse(text).policy_options["spread_ticks"] == 10  # rate / 100
    t_end, sensor_rate = 40.0, 1000.0
    etas, _, status = closed_loop(text, 2.0, t_end, 1000.0, sensor_rate)
    dimless = dimensionless_errors(etas, np.array(SIM.eta_d))
    assert dimless[0].max() > 2.5  # it started far off
    last = int(CONVERGENCE_WINDOW * sensor_rate)
    assert dimless[-last:].max() < 1.0, dimless[-last:].max(axis=0)  # the simulator's "converged"
    assert status.switches >= 2


def test_the_papers_rule_does_not_converge_there():
    """The same loop with the paper's rule: the predictive result above is the policy's."""
    etas, _, _ = closed_loop('[loop]\nrate = 1000\n[controller]\ntilt_duration = 2.0\nswitching_policy = "paper"\n',
                             2.0, 40.0, 1000.0, 100.0)
    dimless = dimensionless_errors(etas, np.array(SIM.eta_d))
    assert dimless[-int(CONVERGENCE_WINDOW * 100):].max() > 1.0


@pytest.mark.parametrize("rate, spread", [(100.0, None), (1000.0, 10)])
def test_the_predictive_node_is_tturt_simulate_tick_by_tick(rate, spread):
    """At 100 Hz the daemon's predictive policy (spread 1 = rate / 100) is simulate's default
    one; at 1 kHz its default spread of 10 ticks is simulate's with spread_ticks = 10."""
    tilt, t_end = 2.0, 30.0
    etas, thrusts, status = closed_loop(f"[loop]\nrate = {rate:g}\n[limits]\nmax_thrust = 1e6\n"
                                        f"[controller]\ntilt_duration = {tilt}\n", tilt, t_end, rate, rate)
    reference = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=tilt, t_end=t_end, control_period=1.0 / rate,
                               switching_policy="predictive",
                               policy_options=None if spread is None else {"spread_ticks": spread})
    np.testing.assert_allclose(etas, reference.eta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(thrusts, reference.thrust, rtol=0, atol=1e-9)
    assert status.switches == reference.switches >= 2
