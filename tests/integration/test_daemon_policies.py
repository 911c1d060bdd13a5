"""tturt-controller's switching policies: the controller's policy (its name and options,
checked against the core's registry), tilt_control and failed_thrusters keys, the YAML the
configuration is written in (comments, flow mappings, anchors, a BOM; duplicate and unknown
keys refused), --print-config round trips, --switching-policy, and the predictive policy
closed in a loop in-process (ControllerNode + SimNode: no sockets, no sleeping)."""
import math
import re
import subprocess

import numpy as np
import pytest

import tturt
from tturt import _node, msgs
from tturt.vehicle.daemons import executable
from tturt.model.names import SWITCHING_POLICIES
from tturt.run.simulation import CONVERGENCE_WINDOW, dimensionless_errors

SIM = tturt.SCENARIOS["simulation"]
POLICIES = SWITCHING_POLICIES  # the registry: names, options, defaults
MS = 1000  # us


def parse(text, source="my.yaml", **kwargs):
    return _node.parse_controller_config(text, source, **kwargs)


def defaults(policy):
    return {o["name"]: o["default"] for o in POLICIES[policy]["options"]}


def config_error(text, **kwargs):
    with pytest.raises(ValueError) as info:
        parse(text, **kwargs)
    return str(info.value)


def policy_block(printed):
    """The `controller: policy:` mapping of a printed configuration, read from its text
    (lines `    key: value` under `  policy:`): {key: str}, without the commented-out lines."""
    block = printed.split("\n  policy:\n", 1)[1]
    values = {}
    for line in block.splitlines():
        if not line.startswith("    "):
            break
        if not line.lstrip().startswith("#"):
            key, value = line.strip().split(": ", 1)
            values[key] = value
    return values


def comments_of(printed, section):
    """The comment lines of the block under `section:` (indented 4), # stripped."""
    block = printed.split(f"\n  {section}:\n", 1)[1]
    lines = []
    for line in block.splitlines():
        if not line.startswith("    "):
            break
        if line.lstrip().startswith("# "):
            lines.append(line.lstrip()[2:])
    return lines


# --- the new keys ----------------------------------------------------------------

def test_the_daemon_defaults_to_the_predictive_policy_while_the_core_keeps_the_papers():
    config = _node.default_controller_config()
    assert config.switching_policy == "predictive"
    assert not config.tilt_control and config.failed_thrusters == []
    assert config.spread_ticks_from_rate
    assert tturt.ControllerParams().policy.kind == tturt._core.SwitchingPolicy.PAPER
    assert tturt.simulate(SIM.eta0, SIM.eta_d, t_end=0.1).options["switching_policy"] == "paper"


@pytest.mark.parametrize("form", ["controller:\n  policy: {name}\n", "controller:\n  policy:\n    name: {name}\n"])
@pytest.mark.parametrize("name", sorted(POLICIES))
def test_every_registry_policy_is_a_switching_policy_with_its_default_options(name, form):
    config = parse(form.format(name=name))  # the shorthand `policy: NAME` or the mapping with `name`
    assert config.switching_policy == name
    assert config.policy_options == defaults(name)  # spread_ticks: 1 at the default 100 Hz


@pytest.mark.parametrize("name_first", [False, True])
def test_policy_options_resolve_wherever_the_name_comes(name_first):
    name = "    name: hysteresis\n"
    options = "    margin: 1.5\n    deadband: 0.1\n"
    config = parse("controller:\n  policy:\n" + (name + options if name_first else options + name))
    assert config.switching_policy == "hysteresis"
    assert config.policy_options == {"deadband": 0.1, "margin": 1.5, "danger": 0.0}


def test_tilt_control_and_failed_thrusters():
    config = parse("controller:\n  tilt_control: true\n  failed_thrusters: [2, 0]\n")
    assert config.tilt_control and config.failed_thrusters == [0, 2]
    assert parse("controller:\n  failed_thrusters: []\n").failed_thrusters == []
    assert parse("controller:\n  failed_thrusters: [\n    3,  # a comment\n    1,\n  ]\n").failed_thrusters == [1, 3]
    assert parse("controller:\n  failed_thrusters:\n    - 3  # a comment\n    - 1\n").failed_thrusters == [1, 3]


@pytest.mark.parametrize("rate, spread", [(1, 1), (100, 1), (149, 1), (150, 2), (1000, 10), (2000, 20)])
def test_predictive_spread_ticks_follows_the_rate_unless_set(rate, spread):
    config = parse(f"loop:\n  rate: {rate}\n")
    assert config.spread_ticks_from_rate and config.policy_options["spread_ticks"] == spread
    config = parse(f"loop:\n  rate: {rate}\ncontroller:\n  policy:\n    spread_ticks: 7\n")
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
    config = parse(f"loop:\n  rate: {rate}\ncontroller:\n  tilt_duration: {tilt}\n")
    budget = max(1, math.floor(250000 / rate))
    assert rollout_ticks_per_tick(config) <= budget
    spread = config.policy_options["spread_ticks"]
    assert spread >= max(1, round(rate / 100))
    if tilt <= 9.5:
        assert spread == max(1, round(rate / 100))


def test_a_spread_too_small_for_the_budget_is_refused():
    text = "loop:\n  rate: 1000\ncontroller:\n  tilt_duration: 2.0\n  policy:\n    spread_ticks: {}\n"
    message = config_error(text.format(3))
    assert message.startswith("my.yaml:6: controller.policy.spread_ticks: one predictive evaluation is 1000 "
                              "rollout ticks")
    assert "set it >= 4" in message
    assert parse(text.format(4))


POLICY_NAMES = '"paper", "hysteresis", "dwell", "rate-gate", "predictive"'
REST_OF_CONTROLLER = ("law, switching_function, tilt_duration, position_reference, angle_reference, policy, "
                      "tilt_control, tilt_allocation, continuous_tilt, failed_thrusters, max_thrust, max_tilt_error, gains, law_terms")


@pytest.mark.parametrize("text, message", [
    # unknown policy: the registry's names
    ("controller:\n  policy: mpc\n", f"my.yaml:2: controller.policy.name: must be one of {POLICY_NAMES}, got mpc"),
    ("controller:\n  policy:\n    name: mpc\n", "my.yaml:3: controller.policy.name: must be one of"),
    ("controller:\n  policy:\n    name: 1\n", "my.yaml:3: controller.policy.name: must be one of"),
    ("controller:\n  policy: [rate-gate]\n",
     "my.yaml:2: controller.policy: expected a policy name or a mapping with `name`, got a list"),
    # an option of another policy, wherever the name is
    ("controller:\n  policy:\n    name: hysteresis\n\n    gate: 0.1\n",
     "my.yaml:5: controller.policy.gate: is not an option of policy 'hysteresis'; its options: deadband, margin"),
    ("controller:\n  policy:\n    deadband: 0.2\n    gate: 0.1\n    name: hysteresis\n",
     "my.yaml:4: controller.policy.gate: is not an option of policy 'hysteresis'"),
    ("controller:\n  policy:\n    name: paper\n    deadband: 0.2\n",
     "my.yaml:4: controller.policy.deadband: is not an option of policy 'paper' (it has none)"),
    ("controller:\n  policy: {name: paper, deadband: 0.2}\n",
     "my.yaml:2: controller.policy.deadband: is not an option of policy 'paper' (it has none)"),
    ("controller:\n  policy:\n    horizon_s: 2\n",
     "my.yaml:3: controller.policy.horizon_s: is not an option of policy 'predictive'"),
    # out of range or not a number
    ("controller:\n  policy:\n    gate: -0.1\n",
     "my.yaml:3: controller.policy.gate: must be > 0 for policy 'predictive', got -0.1"),
    ("controller:\n  policy:\n    deadband: -1\n", "my.yaml:3: controller.policy.deadband: must be >= 0"),
    ("controller:\n  policy:\n    gate: .nan\n", "my.yaml:3: controller.policy.gate: must be finite, got nan"),
    ("controller:\n  policy:\n    gate: nan\n", "my.yaml:3: controller.policy.gate: expected a number, got nan"),
    ("controller:\n  policy:\n    horizon: -.inf\n", "my.yaml:3: controller.policy.horizon: must be finite"),
    ("controller:\n  policy:\n    horizon: .inf\n", "my.yaml:3: controller.policy.horizon: must be finite"),
    ("controller:\n  policy:\n    horizon: inf\n", "my.yaml:3: controller.policy.horizon: must be finite"),
    ("controller:\n  policy:\n    spread_ticks: 2.5\n",
     "my.yaml:3: controller.policy.spread_ticks: must be a whole number"),
    ("controller:\n  policy:\n    spread_ticks: 0\n",
     "my.yaml:3: controller.policy.spread_ticks: must be a whole number"),
    ('controller:\n  policy:\n    gate: "0.1"\n', 'my.yaml:3: controller.policy.gate: expected a number, got "0.1"'),
    ("controller:\n  policy:\n    gate: '0.1'\n", 'my.yaml:3: controller.policy.gate: expected a number, got "0.1"'),
    ("controller:\n  policy:\n    gate: [0.1]\n", "my.yaml:3: controller.policy.gate: expected a number, got a list"),
    ("controller:\n  policy:\n    gate: true\n", "my.yaml:3: controller.policy.gate: expected a number, got true"),
    ("controller:\n  max_thrust: 1_000\n", "my.yaml:2: controller.max_thrust: expected a number, got 1_000"),
    ("controller:\n  policy:\n    spread_ticks: 1_0\n", "my.yaml:3: controller.policy.spread_ticks: expected a number"),
    ("loop:\n  priority: 1_0\n", "my.yaml:2: loop.priority: expected a whole number, got 1_0"),
    # degrees where radians belong
    ("controller:\n  angle_reference: 10\n",
     "my.yaml:2: controller.angle_reference: 10 rad is more than a full turn: angles in files are in radians "
     "(10 deg is 0.17453292519943295 rad)"),
    ("limits:\n  max_setpoint_tilt: 60\n", "my.yaml:2: limits.max_setpoint_tilt: 60 rad is more than a full turn"),
    ("controller:\n  max_tilt_error: -7\n", "my.yaml:2: controller.max_tilt_error: -7 rad is more than a full turn"),
    # duplicate keys (YAML's duplicate tables too), wherever they are
    ("controller:\n  policy:\n    gate: 0.1\n    gate: 0.2\n",
     "my.yaml:4: controller.policy.gate: duplicate key (first at line 3)"),
    ("controller:\n  law: pd\nloop:\n  rate: 200\ncontroller:\n  tilt_control: true\n",
     "my.yaml:5: controller: duplicate key (first at line 1)"),
    ("controller: {policy: {gate: 0.1, gate: 0.2}}\n",
     "my.yaml:1: controller.policy.gate: duplicate key (first at line 1)"),
    # not YAML
    ("controller:\n  policy: [\n", "my.yaml:3: not valid YAML: "),
    ("controller:\n  law: pd\n tilt_control: true\n", "my.yaml:3: not valid YAML: "),
    ("controller:\n  law: pd\n\ttilt_control: true\n", "my.yaml:3: not valid YAML: "),
    ("- controller\n", "my.yaml:1: expected a mapping of keys to values at the top, got a list"),
    # keys of the TOML layout (before 0.2), and a dotted key: unknown keys, each named
    ("policy:\n  gate: 0.1\n",
     "my.yaml:1: policy: unknown key; the file has vehicle, controller, loop, lcm, channels, limits"),
    ("gains:\n  kp: [1, 1, 1, 1, 1, 1]\n", "my.yaml:1: gains: unknown key"),
    ("controller:\n  switching_policy: hysteresis\n",
     f"my.yaml:2: controller.switching_policy: unknown key; controller has {REST_OF_CONTROLLER}"),
    ("limits:\n  max_thrust: 10\n", "my.yaml:2: limits.max_thrust: unknown key; limits has state_timeout"),
    ("controller.law: pd\n", "my.yaml:1: controller.law: unknown key; the file has"),
    # a check across options, placed at the key's line
    ("controller:\n  policy:\n\n    period: 0.001\n", "my.yaml:4: controller.policy.period: must be >= rollout_step"),
    # failed thrusters
    ("controller:\n  failed_thrusters: [0, 4]\n",
     "my.yaml:2: controller.failed_thrusters: thruster indices are whole numbers 0..3, got 4"),
    ("controller:\n  failed_thrusters: [-1]\n", "my.yaml:2: controller.failed_thrusters: thruster indices"),
    ("controller:\n  failed_thrusters: [1.5]\n", "my.yaml:2: controller.failed_thrusters: thruster indices"),
    ("controller:\n  failed_thrusters: [.nan]\n", "my.yaml:2: controller.failed_thrusters: thruster indices"),
    ("controller:\n  failed_thrusters:\n    - 1\n    - x\n",
     "my.yaml:4: controller.failed_thrusters: thruster indices are whole numbers 0..3, got x"),
    ("controller:\n  failed_thrusters: [2, 2]\n", "my.yaml:2: controller.failed_thrusters: thruster 2 is listed twice"),
    ("controller:\n  failed_thrusters: 1\n", "my.yaml:2: controller.failed_thrusters: expected a list"),
    ('controller:\n  failed_thrusters: "0"\n', "my.yaml:2: controller.failed_thrusters: expected a list"),
    ("controller:\n\n  failed_thrusters: [0, 1, 2]\n",
     "my.yaml:3: controller.failed_thrusters: leaves 1 working thruster(s)"),
    ("controller:\n  failed_thrusters: [0, 1, 2, 3]\n",
     "my.yaml:2: controller.failed_thrusters: leaves 0 working thruster(s)"),
    ("controller:\n  tilt_control: 1\n", "my.yaml:2: controller.tilt_control: expected true or false, got 1"),
    ("controller:\n  tilt_control: yes\n", "my.yaml:2: controller.tilt_control: expected true or false, got yes"),
    ('controller:\n  tilt_control: "true"\n', "my.yaml:2: controller.tilt_control: expected true or false"),
])
def test_config_errors_name_file_line_and_field(text, message):
    assert message in config_error(text)


def test_two_failed_thrusters_leave_a_controllable_pair():
    assert parse("controller:\n  failed_thrusters: [0, 1]\n").failed_thrusters == [0, 1]


def test_an_overriding_policy_checks_the_files_options():
    text = "controller:\n  policy:\n    name: hysteresis\n    margin: 1.0\n"
    assert parse(text, switching_policy="hysteresis").policy_options["margin"] == 1.0
    message = config_error(text, switching_policy="predictive")
    assert message.startswith("my.yaml:4: controller.policy.margin: is not an option of policy 'predictive'")
    assert "overridden" in message
    assert parse("controller:\n  policy:\n    gate: 0.3\n", switching_policy="rate-gate").policy_options == {
        "deadband": defaults("rate-gate")["deadband"], "gate": 0.3, "danger": defaults("rate-gate")["danger"]}
    assert "unknown policy 'mpc'; choose one of paper, hysteresis, dwell, rate-gate, predictive" in config_error(
        "", switching_policy="mpc")


# --- YAML ------------------------------------------------------------------------

def same(text, expanded):
    """`text` reads as `expanded` does: the daemon's own output of the two is equal."""
    assert _node.format_controller_config(parse(text)) == _node.format_controller_config(parse(expanded))


def test_a_utf8_bom_at_the_start_is_accepted():
    config = parse("\ufeffloop:\n  rate: 200\n")
    assert config.rate == 200.0
    same("\ufeff# a comment first\nloop:\n  rate: 200\n", "loop:\n  rate: 200\n")
    assert "a TOML configuration" in config_error("\ufeff[loop]\nrate = 200\n")  # and TOML after one is still TOML


def test_comments_anywhere_are_accepted():
    text = ("# a configuration\n"
            "loop:  # the loop\n"
            "  # the rate, Hz\n"
            "  rate: 200  # Hz\n"
            "\n"
            "# the controller\n"
            "controller:\n"
            "  policy:\n"
            "    name: rate-gate  # the gate\n"
            "    # a commented-out option: gate: 5\n"
            "    gate: 0.3\n"
            "  failed_thrusters: [\n"
            "    1,  # a broken one\n"
            "  ]\n")
    config = parse(text)
    assert config.rate == 200.0 and config.switching_policy == "rate-gate"
    assert config.policy_options["gate"] == 0.3 and config.failed_thrusters == [1]


def test_flow_mappings_are_accepted():
    text = ("loop: {rate: 200, priority: 10}\n"
            "controller: {policy: {name: hysteresis, margin: 1.5}, tilt_control: true}\n")
    same(text, "loop:\n  rate: 200\n  priority: 10\ncontroller:\n  policy:\n    name: hysteresis\n"
               "    margin: 1.5\n  tilt_control: true\n")
    config = parse(text)
    assert config.priority == 10 and config.policy_options == {"deadband": 0.4, "margin": 1.5, "danger": 0.0} and config.tilt_control
    same('{"loop": {"rate": 200}, "lcm": {"url": "udpm://239.255.76.67:7668?ttl=0"}}',  # JSON is YAML too
         "loop:\n  rate: 200\nlcm:\n  url: udpm://239.255.76.67:7668?ttl=0\n")


def test_anchors_and_aliases_are_accepted():
    same("controller:\n  policy:\n    name: rate-gate\n    deadband: &g 0.3\n    gate: *g\n",
         "controller:\n  policy:\n    name: rate-gate\n    deadband: 0.3\n    gate: 0.3\n")
    assert parse("controller:\n  policy:\n    name: rate-gate\n    deadband: &g 0.3\n    gate: *g\n"
                 ).policy_options == {"deadband": 0.3, "gate": 0.3, "danger": 0.0}
    slopes = "[0.95, 0.95, 0.44, 0.47, 0.3, 0.94]"
    same(f"controller:\n  gains:\n    lambda: &l {slopes}\n    a: *l\n",
         f"controller:\n  gains:\n    lambda: {slopes}\n    a: {slopes}\n")
    # an alias of a value that is bad where it lands is still refused
    assert "controller.policy.gate: must be > 0" in config_error(
        "controller:\n  policy:\n    deadband: &zero 0\n    gate: *zero\n")


def test_quoted_strings_and_their_escapes():
    config = parse('channels:\n  state: "MY\\x5FSTATE"\n  status: \'MY_STATUS\'\n'
                   'lcm: {url: "udpm://239.255.76.67:7668?ttl=0"}\n')
    assert config.channels["state"] == "MY_STATE" and config.channels["status"] == "MY_STATUS"
    assert config.lcm_url == "udpm://239.255.76.67:7668?ttl=0"
    assert 'channels.state: a channel name holds only A-Z a-z 0-9 _ - / (LCM subscribes by regular expression), ' \
        'got "A\\x09B"' in config_error('channels:\n  state: "A\\tB"\n')
    # an unterminated quote is refused (yaml-cpp reads it to the end of the text, and that is no URL)
    config_error('lcm:\n  url: "udpm://239.255.76.67:7667?ttl=0\nloop:\n  rate: 200\n')


def test_an_unknown_key_is_refused_naming_it_and_what_is_there():
    message = config_error("controller:\n  gains:\n    kq: [1, 1, 1, 1, 1, 1]\n")
    assert message == "my.yaml:3: controller.gains.kq: unknown key (did you mean kp?); controller.gains has kp, kd, p, lambda, a"
    message = config_error("loop:\n  rate: 200\n  rat: 100\n")
    assert message.startswith("my.yaml:3: loop.rat: unknown key (did you mean rate?); loop has rate, status_rate, realtime, priority")
    assert "vehicle.masses: unknown key" in config_error("vehicle:\n  masses: [1, 1, 1, 1, 1, 1]\n")


@pytest.mark.parametrize("text", [
    "[loop]\nrate = 200\n",
    "# tturt-controller configuration\n\n[controller]\nswitching_policy = \"paper\"\n",
    "  [policy]  \ngate = 0.1\n",
])
def test_a_toml_text_is_refused_with_the_migration_hint(text):
    assert config_error(text) == ("my.yaml: a TOML configuration (before tturt 0.2); the configuration is YAML now: "
                                  "convert it with `tturt config migrate my.yaml > config.yaml`")


def test_a_vehicle_file_is_read_relative_to_the_base_dir(tmp_path):
    (tmp_path / "heavy.yaml").write_text("mass: [100, 133.04, 168.57, 4.47, 9.26, 8.1]\n")
    text = "vehicle: heavy.yaml\n"
    config = _node.parse_controller_config(text, str(tmp_path / "c.yaml"), base_dir=str(tmp_path))
    printed = _node.format_controller_config(config)
    assert "\n  mass: [100, 133.04, 168.57, 4.47, 9.26, 8.1]\n" in printed  # the shipped: 96.3 kg
    assert printed == _node.format_controller_config(parse(
        "vehicle:\n  mass: [100, 133.04, 168.57, 4.47, 9.26, 8.1]\n"))
    message = config_error(text)  # base_dir ".": not there
    assert message == "my.yaml:1: vehicle: file ./heavy.yaml does not exist"
    (tmp_path / "heavy.yaml").write_text("mass: [100, 133.04, 168.57, 4.47, 9.26, 8.1]\nmas: 1\n")
    with pytest.raises(ValueError, match=re.escape(f"{tmp_path / 'heavy.yaml'}:2: vehicle.mas: unknown key")):
        _node.parse_controller_config(text, "c.yaml", base_dir=str(tmp_path))


# --- --print-config ------------------------------------------------------------------

@pytest.mark.parametrize("text", [
    "loop:\n  rate: 500\ncontroller:\n  policy:\n    name: hysteresis\n    margin: 1.25\n    deadband: 0.125\n"
    "  tilt_control: true\n  failed_thrusters: [3]\n",
    "controller:\n  policy:\n    name: dwell\n    dwell_factor: 2\n",
    "controller:\n  policy:\n    name: rate-gate\n    gate: 0.05\n",
    "controller:\n  policy: paper\n  failed_thrusters: [0, 2]\n",
    "loop:\n  rate: 1000\ncontroller:\n  policy:\n    horizon: 2.5\n    period: 0.2\n    stay: 0.25\n"
    "    rollout_step: 0.02\n",
    "loop:\n  rate: 1000\ncontroller:\n  policy:\n    spread_ticks: 4\n",
    "controller:\n  policy:\n    gate: 0.30000000000000004\n    deadband: 1e-300\n",
])
def test_print_config_round_trips_the_policy_and_its_options(text):
    config = parse(text)
    printed = _node.format_controller_config(config)
    again = parse(printed, "printed.yaml")  # the daemon's own parser reads what it prints
    assert _node.format_controller_config(again) == printed
    for name in ("switching_policy", "policy_options", "spread_ticks_from_rate", "tilt_control",
                 "failed_thrusters", "rate"):
        assert getattr(again, name) == getattr(config, name), name


@pytest.mark.parametrize("name", sorted(POLICIES))
def test_print_config_writes_the_chosen_policys_options_and_docs_from_the_registry(name):
    printed = _node.format_controller_config(parse(f"loop:\n  rate: 1000\ncontroller:\n  policy: {name}\n"))
    written = policy_block(printed)
    assert written.pop("name") == name
    options = defaults(name)
    if "spread_ticks" in options:  # left to follow the rate: written commented out, with why
        assert "spread_ticks" not in written
        assert "\n    # (follows loop.rate while not set) spread_ticks: 10\n" in printed
        del options["spread_ticks"]
    assert {key: float(value) for key, value in written.items()} == options
    assert list(written) == list(options)  # in registry order
    comments = comments_of(printed, "policy")
    assert comments[0] == f"one of {', '.join(POLICIES)}: {POLICIES[name]['doc']}"
    for option in POLICIES[name]["options"]:
        doc = f"{option['unit']}: {option['doc']}" if option["unit"] else option["doc"]
        assert doc in comments, (option["name"], comments)


# --- the executable: --switching-policy ------------------------------------------------

def run_controller(*args):
    return subprocess.run([str(executable("tturt-controller")), *args], capture_output=True, text=True,
                          timeout=30, stdin=subprocess.DEVNULL)


def test_switching_policy_on_the_command_line_overrides_the_file(tmp_path):
    proc = run_controller("--switching-policy", "rate-gate", "--print-config")
    assert proc.returncode == 0, proc.stderr
    assert parse(proc.stdout, "printed.yaml").switching_policy == "rate-gate"
    assert policy_block(proc.stdout)["name"] == "rate-gate"
    path = tmp_path / "c.yaml"
    path.write_text("controller:\n  policy: dwell\n")
    proc = run_controller("--config", str(path), "--print-config")
    assert proc.returncode == 0 and parse(proc.stdout, "printed.yaml").switching_policy == "dwell", proc.stderr
    proc = run_controller("--config", str(path), "--switching-policy", "paper", "--print-config")
    assert proc.returncode == 0, proc.stderr
    assert parse(proc.stdout, "printed.yaml").switching_policy == "paper"
    assert policy_block(proc.stdout) == {"name": "paper"}
    # --rate keeps the predictive evaluation spread over about 10 ms
    proc = run_controller("--rate", "2000", "--print-config")
    assert "\n    # (follows loop.rate while not set) spread_ticks: 20\n" in proc.stdout


def test_a_bad_switching_policy_on_the_command_line_exits_2_listing_the_names():
    proc = run_controller("--switching-policy", "mpc", "--no-realtime")
    assert proc.returncode == 2
    first = proc.stderr.splitlines()[0]
    assert "--switching-policy" in first and "'mpc'" in first
    assert "paper, hysteresis, dwell, rate-gate, predictive" in first
    assert len(proc.stderr.splitlines()) == 1 and "--help" in first  # one line, pointing at the usage
    assert "--switching-policy NAME" in run_controller("--help").stdout


@pytest.mark.parametrize("text, override, message", [
    ("controller:\n  policy:\n    name: hysteresis\n    margin: 1.0\n", "predictive",
     "c.yaml:4: controller.policy.margin: is not an option of policy 'predictive'"),
    ("controller:\n  policy:\n    gate: .nan\n", None, "c.yaml:3: controller.policy.gate: must be finite"),
    ("controller:\n  failed_thrusters: [1, 2, 3]\n", None, "c.yaml:2: controller.failed_thrusters: leaves 1"),
    ("controller:\n  policy:\n    gate: 0.1\n    gate: 0.2\n", None,
     "c.yaml:4: controller.policy.gate: duplicate key (first at line 3)"),
])
def test_config_errors_of_the_new_keys_exit_2_with_one_line(tmp_path, text, override, message):
    path = tmp_path / "c.yaml"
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
    etas, thrusts = [], []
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
    text = "loop:\n  rate: 1000\ncontroller:\n  tilt_duration: 2.0\n"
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
    etas, _, _ = closed_loop("loop:\n  rate: 1000\ncontroller:\n  tilt_duration: 2.0\n  policy: paper\n",
                             2.0, 40.0, 1000.0, 100.0)
    dimless = dimensionless_errors(etas, np.array(SIM.eta_d))
    assert dimless[-int(CONVERGENCE_WINDOW * 100):].max() > 1.0


@pytest.mark.parametrize("rate, spread", [(100.0, None), (1000.0, 10)])
def test_the_predictive_node_is_tturt_simulate_tick_by_tick(rate, spread):
    """At 100 Hz the daemon's predictive policy (spread 1 = rate / 100) is simulate's default
    one; at 1 kHz its default spread of 10 ticks is simulate's with spread_ticks = 10."""
    tilt, t_end = 2.0, 30.0
    etas, thrusts, status = closed_loop(f"loop:\n  rate: {rate:g}\ncontroller:\n  max_thrust: 600\n"
                                        f"  tilt_duration: {tilt}\nlimits:\n  setpoint_speed: .inf\n"
                                        "  setpoint_turn_rate: .inf\n", tilt, t_end, rate, rate)
    reference = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=tilt, t_end=t_end, control_period=1.0 / rate,
                               switching_policy="predictive",
                               policy_options=None if spread is None else {"spread_ticks": spread})
    np.testing.assert_allclose(etas, reference.eta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(thrusts, reference.thrust, rtol=0, atol=1e-9)
    assert status.switches == reference.switches >= 2
