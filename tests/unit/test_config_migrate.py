"""`tturt config`: TOML configurations (before tturt 0.2) migrated to YAML, and the
show and check subcommands, called in-process (their funcs with an argparse Namespace)."""
import argparse
import re

import pytest

from tturt import _node
from tturt.cli.config import add_parser, cmd_check, cmd_migrate, cmd_show
from tturt.vehicle.config import migrate_toml

# The TOML template shipped before 0.2 (config/controller.toml), a representative subset
# of it: every table, the full [policy] and [gains] tables, comments as they were.
OLD_TEMPLATE = """\
# tturt-controller configuration (TOML, read by tturt-controller --config FILE). Every
# table and key is optional: a missing key keeps the built-in default. Units are SI,
# angles in radians.

# Control loop.
[loop]
# Hz, control loop rate, 1 to 2000; the control period is 1 / rate
rate = 100
# true: try SCHED_FIFO scheduling at `priority` and mlockall
realtime = true
# SCHED_FIFO priority, integer 1 to 99
priority = 50

# LCM transport.
[lcm]
# LCM provider URL (udpm://group:port?ttl=N; ttl=0 stays on this host)
url = "udpm://239.255.76.67:7667?ttl=0"

# LCM channel names (non-empty, no whitespace).
[channels]
# vehicle state in (vehicle_state_t)
state = "TTURT_STATE"
# thrust commands out (thrust_command_t)
thrust = "TTURT_THRUST"

# Switching PD / PD-SMC hovering controller (paper eqs. 11-15).
[controller]
# control law: "pd" or "pdsmc"
law = "pdsmc"
# s, time to tilt between configurations (thrust off)
tilt_duration = 0.6
# rad, angle error of dimensionless error 1 (here 10 deg)
angle_reference = 0.17453292519943295
# switching policy (when to change configuration), one of "paper", "hysteresis", "dwell",
# "rate-gate", "predictive"; its options go in [policy]
switching_policy = "predictive"
# failed thrusters, never allocated: indices 0..3, e.g. [0, 2]; [] for none; at least two must work
failed_thrusters = []

# Options of the switching policy "predictive" ([controller] switching_policy): when the rate gate
# would leave, roll the controller's model forward along 'switch now' and 'stay, then the rate
# gate', and leave only if switching now is better. Only this policy's options are accepted here; a
# missing one keeps its default.
[policy]
# references, stay while the other half's largest dimensionless error is below this; >= 0
deadband = 0.4
# references, do not leave while a DOF of this half would coast more than this during one tilt; > 0
gate = 0.1
# s, rollout length after one tilt (T_tilt + horizon); > 0
horizon = 3
# s, time between evaluations; > 0
period = 0.1
# s, how long the 'stay' branch holds before the rate gate decides; > 0
stay = 0.5
# s, control period and RK4 step inside the rollouts; > 0
rollout_step = 0.01
# ticks, control ticks one evaluation is spread over (1: all in one tick); a whole number >= 1.
# While not set (commented out, as here) it is max(1, round(rate / 100)), so that one evaluation
# spreads over about 10 ms whatever the loop rate, or more where a very long tilt or horizon would
# not fit in 25 % of those ticks: 1 at 100 Hz
# spread_ticks = 1

# Per-DOF gains, 6 numbers in eta order [x, y, z, roll, pitch, yaw]; defaults: the
# paper's Table 1. Each DOF needs lambda > 0, kp > 0, p >= 0, a > 0 and
# kd - lambda * M > 0 (eq. 18, M: the model's mass and added mass).
[gains]
# Kp, proportional: N/m (x, y, z), N m/rad (roll, pitch, yaw)
kp = [44.46, 150.35, 40.39, 5.16, 43.43, 11.4]
# Kd, derivative: N s/m (x, y, z), N m s/rad (roll, pitch, yaw)
kd = [439.86, 996.01, 103.06, 3.14, 41.11, 60.85]
# P, sliding term amplitude: N (x, y, z), N m (roll, pitch, yaw)
p = [41.63, 40.94, 58.45, 2.78, 3.62, 7.91]
# Lambda, sliding surface s = e_dot + Lambda e: 1/s
lambda = [0.95, 0.95, 0.44, 0.47, 0.3, 0.94]
# a, switching function slope: s/m (x, y, z), s/rad (roll, pitch, yaw)
a = [15.49, 13.28, 1.87, 5.49, 3.04, 1.95]

# What the controller accepts and commands.
[limits]
# N per thruster; larger commands are scaled down, keeping direction
max_thrust = 60
# s; an older state means zero thrust from the next tick
state_timeout = 0.1
# m, [x, y, z] earth frame (NED, z down): set points outside the box are rejected
workspace_min = [-10, -10, 0]
# rad, max |roll|, |pitch| of a set point, in (0, 85 deg] (here 60 deg)
max_setpoint_tilt = 1.0471975511965976
# rad, thrust only while the measured tilt is this close to the configuration's (here 5 deg)
max_tilt_error = 0.08726646259971647
"""

# The same values in the new layout.
SAME_IN_YAML = """\
loop:
  rate: 100
  realtime: true
  priority: 50
lcm:
  url: udpm://239.255.76.67:7667?ttl=0
channels:
  state: TTURT_STATE
  thrust: TTURT_THRUST
controller:
  law: pdsmc
  tilt_duration: 0.6
  angle_reference: 0.17453292519943295
  failed_thrusters: []
  max_thrust: 60
  max_tilt_error: 0.08726646259971647
  policy:
    name: predictive
    deadband: 0.4
    gate: 0.1
    horizon: 3
    period: 0.1
    stay: 0.5
    rollout_step: 0.01
  gains:
    kp: [44.46, 150.35, 40.39, 5.16, 43.43, 11.4]
    kd: [439.86, 996.01, 103.06, 3.14, 41.11, 60.85]
    p: [41.63, 40.94, 58.45, 2.78, 3.62, 7.91]
    lambda: [0.95, 0.95, 0.44, 0.47, 0.3, 0.94]
    a: [15.49, 13.28, 1.87, 5.49, 3.04, 1.95]
limits:
  state_timeout: 0.1
  workspace_min: [-10, -10, 0]
  max_setpoint_tilt: 1.0471975511965976
"""

HEADER = "# Converted from "


def body(migrated: str) -> str:
    """The migrated YAML without its 'converted from' header: format_controller_config's text."""
    lines = migrated.splitlines(keepends=True)
    assert lines[0].startswith(HEADER)
    start = next(i for i, line in enumerate(lines) if not line.startswith("#") or line.startswith("# tturt-controller"))
    return "".join(lines[start:])


def migrated_config(toml: str, source: str = "old.toml"):
    """Migrates, and reads the YAML back with the daemon's reader."""
    text = migrate_toml(toml, source)
    return text, _node.parse_controller_config(text, "new.yaml")


def test_old_template_migrates_to_the_same_configuration_as_its_yaml():
    text, config = migrated_config(OLD_TEMPLATE)
    assert text.startswith(f"{HEADER}old.toml") and "`tturt config migrate`" in text.splitlines()[0]
    expected = _node.format_controller_config(_node.parse_controller_config(SAME_IN_YAML, "same.yaml"))
    assert body(text) == expected  # exactly the daemon's own full annotated YAML of it
    assert _node.format_controller_config(config) == expected  # and it reads back to the same configuration
    assert config.switching_policy == "predictive" and config.rate == 100 and config.max_thrust == 60
    assert config.spread_ticks_from_rate  # commented out in the TOML: still follows the rate


def test_old_template_values_are_the_defaults():
    # The shipped TOML template held the defaults: so does its migration.
    _, config = migrated_config(OLD_TEMPLATE)
    assert _node.format_controller_config(config) == _node.format_controller_config(
        _node.default_controller_config())


def test_toml_digit_separators_are_read_as_toml_reads_them():
    # 1_000 is TOML's 1000 (a YAML reader would refuse it): the TOML reader reads it, not the YAML one.
    text, config = migrated_config("[loop]\nrate = 1_000\n")
    assert config.rate == 1000
    assert re.search(r"^  rate: 1000$", text, re.M)
    # spread_ticks, not set, follows the new rate: max(1, round(1000 / 100)) = 10
    assert config.spread_ticks_from_rate and config.policy_options["spread_ticks"] == 10


def test_switching_policy_and_its_options_land_in_controller_policy():
    text, config = migrated_config('[controller]\nswitching_policy = "rate-gate"\n[policy]\ngate = 0.2\n')
    assert config.switching_policy == "rate-gate" and config.policy_options == {"deadband": 0.4, "gate": 0.2, "danger": 0.0}
    policy = text[text.index("\n  policy:\n"):]
    assert re.search(r"^    name: rate-gate$", policy, re.M) and re.search(r"^    gate: 0.2$", policy, re.M)


def test_limits_max_thrust_lands_in_controller_max_thrust():
    text, config = migrated_config("[limits]\nmax_thrust = 40\nstate_timeout = 0.25\n")
    assert config.max_thrust == 40 and config.state_timeout == 0.25
    controller = text[text.index("\ncontroller:\n"):text.index("\nloop:\n")]
    assert re.search(r"^  max_thrust: 40$", controller, re.M)
    limits = text[text.index("\nlimits:\n"):]
    assert "max_thrust" not in limits and re.search(r"^  state_timeout: 0.25$", limits, re.M)


def test_every_old_key_has_its_place():
    toml = """\
[loop]
rate = 200
status_rate = 5
realtime = false
priority = 10
[lcm]
url = "udpm://239.255.76.67:7701?ttl=0"
[channels]
state = "S"
setpoint = "SP"
thrust = "T"
status = "ST"
[controller]
law = "pd"
switching_function = "saturation"
tilt_duration = 0.8
position_reference = 0.2
angle_reference = 0.2
switching_policy = "hysteresis"
tilt_control = true
failed_thrusters = [1]
[policy]
margin = 0.3
[gains]
kp = [40, 150, 40, 5, 43, 11]
[limits]
max_thrust = 50
max_tilt_error = 0.05
state_timeout = 0.2
workspace_min = [-5, -5, 0]
workspace_max = [5, 5, 20]
max_setpoint_tilt = 0.5
max_state_distance = 500
max_state_tilt = 1.2
max_state_speed = 5
max_state_rate = 4
"""
    same = """\
loop: {rate: 200, status_rate: 5, realtime: false, priority: 10}
lcm: {url: "udpm://239.255.76.67:7701?ttl=0"}
channels: {state: S, setpoint: SP, thrust: T, status: ST}
controller:
  law: pd
  switching_function: saturation
  tilt_duration: 0.8
  position_reference: 0.2
  angle_reference: 0.2
  policy: {name: hysteresis, margin: 0.3}
  tilt_control: true
  failed_thrusters: [1]
  gains: {kp: [40, 150, 40, 5, 43, 11]}
  max_thrust: 50
  max_tilt_error: 0.05
limits: {state_timeout: 0.2, workspace_min: [-5, -5, 0], workspace_max: [5, 5, 20], max_setpoint_tilt: 0.5,
         max_state_distance: 500, max_state_tilt: 1.2, max_state_speed: 5, max_state_rate: 4}
"""
    text, config = migrated_config(toml)
    assert body(text) == _node.format_controller_config(_node.parse_controller_config(same, "same.yaml"))
    assert config.law != _node.default_controller_config().law and config.failed_thrusters == [1]


def test_unset_spread_ticks_keeps_following_the_rate():
    text, config = migrated_config("[loop]\nrate = 300\n[policy]\nhorizon = 2\n")
    assert config.spread_ticks_from_rate
    assert re.search(r"^    # \(follows loop.rate while not set\) spread_ticks: 3$", text, re.M)
    assert not re.search(r"^\s*spread_ticks:", text, re.M)
    # Read back and given another rate, it follows that rate too.
    faster = _node.parse_controller_config(text.replace("  rate: 300\n", "  rate: 1000\n"), "new.yaml")
    assert faster.spread_ticks_from_rate and faster.policy_options["spread_ticks"] == 10


def test_set_spread_ticks_is_kept():
    text, config = migrated_config("[policy]\nspread_ticks = 2\n")
    assert not config.spread_ticks_from_rate and config.policy_options["spread_ticks"] == 2
    assert re.search(r"^    spread_ticks: 2$", text, re.M)


@pytest.mark.parametrize("toml, message", [
    ("[loop]\nspeed = 1\n", "old.toml: [loop] speed: unknown key; [loop] has rate, status_rate, realtime, priority"),
    ("[gains]\nki = [1, 1, 1, 1, 1, 1]\n", "old.toml: [gains] ki: unknown key"),
    ("[limits]\nmax_speed = 1\n", "old.toml: [limits] max_speed: unknown key"),
    ("[vehicle]\nmass = 1\n", "old.toml: [vehicle]: unknown table; the tables are [loop], [lcm]"),
    ("rate = 100\n", "old.toml: rate: a key outside any table"),
    ("[[loop]]\nrate = 100\n", "old.toml: [loop]: expected a table, got an array of tables"),
    ("[policy]\nname = \"paper\"\n", "old.toml: [policy] name: unknown key; the policy is [controller] switching_policy"),
    ("[controller]\ntilt_duration = 1979-05-27\n", "old.toml: [controller] tilt_duration: expected a number, true/false"),
])
def test_unknown_tables_and_keys_are_refused_by_name(toml, message):
    with pytest.raises(ValueError) as error:
        migrate_toml(toml, "old.toml")
    assert str(error.value).startswith(message)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("toml, old, daemon", [
    ("[loop]\nrate = 5000\n", "[loop] rate", "loop.rate: must be in [1, 2000] Hz, got 5000"),
    ("[loop]\npriority = 50.5\n", "[loop] priority", "loop.priority: expected a whole number, got 50.5"),
    ("[controller]\nlaw = \"pid\"\n", "[controller] law", 'controller.law: must be one of "pd", "pdsmc", got "pid"'),
    ("[controller]\nswitching_policy = \"fast\"\n", "[controller] switching_policy", "controller.policy.name: must be one of"),
    ("[controller]\nswitching_policy = \"paper\"\n[policy]\ngate = 0.1\n", "[policy] gate",
     "controller.policy.gate: is not an option of policy 'paper' (it has none)"),
    ("[gains]\nkd = [1, 996.01, 103.06, 3.14, 41.11, 60.85]\n", "[gains] kd", "controller.gains.kd[x]: breaks the stability"),
    ("[limits]\nmax_tilt_error = 1.0\n", "[limits] max_tilt_error", "controller.max_tilt_error: must be in (0, 45 deg]"),
    # TOML's inf reaches the daemon as a number (not as a string it would refuse as one): its verdict
    ("[limits]\nmax_thrust = inf\n", "[limits] max_thrust", "controller.max_thrust: must be finite and > 0 on a vehicle, got inf"),
    ("[limits]\nstate_timeout = -inf\n", "[limits] state_timeout", "limits.state_timeout: must be in (0, 2] s"),
    ("[controller]\ntilt_duration = nan\n", "[controller] tilt_duration", "controller.tilt_duration: must be 0 (an instant servo, simulated) or in [0.05, 60] s"),
    ("[loop]\nrate = \"100\"\n", "[loop] rate", 'loop.rate: expected a number, got "100"'),
])
def test_values_are_judged_by_the_daemon(toml, old, daemon):
    with pytest.raises(ValueError) as error:
        migrate_toml(toml, "old.toml")
    message = str(error.value)
    # The source and the TOML key the user wrote, then the daemon's message (no line number:
    # the daemon's lines would be those of the converted text, not of the TOML file).
    assert message.startswith(f"old.toml: {old}: {daemon}"), message
    assert "\n" not in message


def test_a_daemon_message_is_the_one_the_same_yaml_gets():
    with pytest.raises(ValueError) as from_yaml:
        _node.parse_controller_config("loop:\n  rate: 5000\n", "new.yaml")
    with pytest.raises(ValueError) as from_toml:
        migrate_toml("[loop]\nrate = 5000\n", "old.toml")
    assert str(from_yaml.value) == "new.yaml:2: loop.rate: must be in [1, 2000] Hz, got 5000"
    assert str(from_toml.value).endswith(str(from_yaml.value).split(": ", 1)[1])


@pytest.mark.parametrize("garbage", ["[loop\nrate = 1\n", "rate = = 1\n", "[loop]\nrate = 1\nrate = 2\n",
                                     "loop:\n  rate: 100\n", "\x00\x01"])
def test_garbage_is_a_one_line_error(garbage):
    with pytest.raises(ValueError) as error:
        migrate_toml(garbage, "old.toml")
    message = str(error.value)
    assert message.startswith("old.toml: not valid TOML: ") and "\n" not in message


def test_default_source_is_named():
    with pytest.raises(ValueError, match=r"^<toml>: \[loop\] speed: unknown key"):
        migrate_toml("[loop]\nspeed = 1\n")


def test_empty_toml_is_the_defaults():
    text, config = migrated_config("# nothing set\n")
    assert body(text) == _node.format_controller_config(_node.default_controller_config())


# --- the subcommands' funcs -------------------------------------------------------------

def parse_args(*argv):
    """`tturt config ...` as the CLI will parse it once add_parser is wired in."""
    parser = argparse.ArgumentParser(prog="tturt")
    add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(["config", *argv])


def test_subcommands_parse_to_their_funcs():
    assert parse_args("migrate", "a.toml").func is cmd_migrate
    assert parse_args("migrate", "a.toml", "--out", "b.yaml").out == "b.yaml"
    assert parse_args("show").func is cmd_show and parse_args("show").file is None
    assert parse_args("check", "c.yaml").func is cmd_check
    assert parse_args("show", "--switching-policy", "dwell").switching_policy == "dwell"
    with pytest.raises(SystemExit):
        parse_args()  # a config subcommand is required
    with pytest.raises(SystemExit):
        parse_args("check", "c.yaml", "--switching-policy", "bogus")  # a registry name


def test_migrate_prints_the_yaml(tmp_path, capsys):
    old = tmp_path / "controller.toml"
    old.write_text(OLD_TEMPLATE)
    assert cmd_migrate(argparse.Namespace(file=str(old), out=None)) == 0
    printed = capsys.readouterr().out
    assert printed == migrate_toml(OLD_TEMPLATE, str(old))
    assert printed.startswith(f"{HEADER}{old}")


def test_migrate_writes_out_and_the_result_checks(tmp_path, capsys):
    old = tmp_path / "controller.toml"
    old.write_text('[loop]\nrate = 200\n[controller]\nswitching_policy = "rate-gate"\n[policy]\ngate = 0.2\n')
    new = tmp_path / "controller.yaml"
    assert cmd_migrate(argparse.Namespace(file=str(old), out=str(new))) == 0
    assert capsys.readouterr().out == f"wrote {new}\n"
    assert new.read_text() == migrate_toml(old.read_text(), str(old))
    assert cmd_check(argparse.Namespace(file=str(new), switching_policy=None)) == 0
    assert capsys.readouterr().out == f"{new}: ok (rate-gate policy, 200 Hz)\n"
    # The daemon reads the file the same (vehicle files relative to it, etc.)
    assert _node.load_controller_config(str(new)).policy_options == {"deadband": 0.4, "gate": 0.2,
                                                                        "danger": 0.0}


def test_migrate_refuses_to_overwrite_its_input(tmp_path):
    old = tmp_path / "controller.toml"
    old.write_text(OLD_TEMPLATE)
    for out in (str(old), str(tmp_path / "." / "controller.toml")):
        with pytest.raises(ValueError, match="is the TOML file being migrated"):
            cmd_migrate(argparse.Namespace(file=str(old), out=out))
    assert old.read_text() == OLD_TEMPLATE


def test_migrate_checks_the_output_before_the_work(tmp_path):
    # A bad --out is reported even though the input is missing too: it is checked first.
    with pytest.raises(ValueError, match=r"^--out .*: the folder .*missing does not exist"):
        cmd_migrate(argparse.Namespace(file=str(tmp_path / "absent.toml"), out=str(tmp_path / "missing" / "new.yaml")))
    with pytest.raises(ValueError, match=r"^--out .*: is a folder"):
        cmd_migrate(argparse.Namespace(file=str(tmp_path / "absent.toml"), out=str(tmp_path)))


def test_migrate_bad_input_files(tmp_path):
    with pytest.raises(ValueError, match="absent.toml: cannot read: No such file"):
        cmd_migrate(argparse.Namespace(file=str(tmp_path / "absent.toml"), out=None))
    with pytest.raises(ValueError, match="is a folder"):
        cmd_migrate(argparse.Namespace(file=str(tmp_path), out=None))
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe[loop]")
    with pytest.raises(ValueError, match="not UTF-8 text"):
        cmd_migrate(argparse.Namespace(file=str(binary), out=None))
    already = tmp_path / "controller.yaml"
    already.write_text("loop:\n  rate: 100\n")
    with pytest.raises(ValueError, match=r"not valid TOML: .*tturt config check"):
        cmd_migrate(argparse.Namespace(file=str(already), out=None))
    bad = tmp_path / "bad.toml"
    bad.write_text("[loop]\nrate = 5000\n")
    out = tmp_path / "new.yaml"
    with pytest.raises(ValueError, match=re.escape(f"{bad}: [loop] rate: loop.rate: must be in [1, 2000] Hz")):
        cmd_migrate(argparse.Namespace(file=str(bad), out=str(out)))
    assert not out.exists()  # nothing written on an error


def test_show_defaults_and_a_file(tmp_path, capsys):
    assert cmd_show(argparse.Namespace(file=None, switching_policy=None)) == 0
    assert capsys.readouterr().out == _node.format_controller_config(_node.default_controller_config())
    config = tmp_path / "controller.yaml"
    config.write_text("loop:\n  rate: 400\n")
    assert cmd_show(argparse.Namespace(file=str(config), switching_policy=None)) == 0
    printed = capsys.readouterr().out
    assert re.search(r"^  rate: 400$", printed, re.M)
    assert re.search(r"^    # \(follows loop.rate while not set\) spread_ticks: 4$", printed, re.M)
    assert cmd_show(argparse.Namespace(file=str(config), switching_policy="dwell")) == 0
    assert re.search(r"^    name: dwell$", capsys.readouterr().out, re.M)
    assert cmd_show(argparse.Namespace(file=None, switching_policy="paper")) == 0
    assert re.search(r"^    name: paper$", capsys.readouterr().out, re.M)


def test_check_reports_ok_or_the_daemons_error(tmp_path, capsys):
    good = tmp_path / "good.yaml"
    good.write_text("controller:\n  policy: {name: hysteresis}\nloop:\n  rate: 250\n")
    assert cmd_check(argparse.Namespace(file=str(good), switching_policy=None)) == 0
    assert capsys.readouterr().out == f"{good}: ok (hysteresis policy, 250 Hz)\n"
    bad = tmp_path / "bad.yaml"
    bad.write_text("loop:\n  rate: 5000\n")
    with pytest.raises(ValueError, match=re.escape(f"{bad}:2: loop.rate: must be in [1, 2000] Hz, got 5000")):
        cmd_check(argparse.Namespace(file=str(bad), switching_policy=None))
    old = tmp_path / "old.toml"
    old.write_text(OLD_TEMPLATE)
    with pytest.raises(ValueError, match="tturt config migrate"):  # the daemon's hint for a TOML file
        cmd_check(argparse.Namespace(file=str(old), switching_policy=None))
    with pytest.raises(ValueError, match="cannot read"):
        cmd_check(argparse.Namespace(file=str(tmp_path / "absent.yaml"), switching_policy=None))
    assert capsys.readouterr().out == ""
