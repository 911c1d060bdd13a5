"""Checked channel names and plausible limits: what LCM cannot carry (a regex
metacharacter, a name over 63 characters, a NUL) and values that are a unit mistaken
(100 for 100 ms, 500 m/s, 60,000 N, 0.6 ms) are refused by the daemon's config reader,
so by `tturt config check` and both daemons, naming the field, with exit 2."""
import subprocess

import pytest

from tturt import _core, _node
from tturt.vehicle.daemons import executable

from cli_helpers import tturt_cli


def error_of(text: str) -> str:
    with pytest.raises(ValueError) as info:
        _node.parse_controller_config(text, "my.yaml")
    return str(info.value)


BAD_CHANNELS = {
    "TTURT(": "holds only A-Z a-z 0-9 _ - /",  # an unbalanced group: the subscriber's regex crashed
    "TTURT[": "holds only A-Z a-z 0-9 _ - /",
    "TT.STATE": "holds only A-Z a-z 0-9 _ - /",  # '.' subscribes to TTxSTATE too
    "T" * 64: "at most 63 characters (LCM's limit), this one 64",  # published nothing
    "TTURT\\0STATE": r'got "TTURT\x00STATE"',  # became TTURT
    "": "must not be empty",
}


@pytest.mark.parametrize("name", list(BAD_CHANNELS))
def test_a_channel_name_lcm_cannot_carry_is_refused_naming_the_field(name):
    message = error_of(f'channels:\n  thrust: "{name}"\n')
    assert message.startswith("my.yaml:2: channels.thrust: ") and BAD_CHANNELS[name] in message, message


def test_channel_names_of_lcms_length_and_characters_are_taken():
    name = "A-b_9/" + "x" * 57
    assert len(name) == 63
    assert _node.parse_controller_config(f"channels:\n  state: {name}\n", "ok.yaml").channels["state"] == name


def test_the_core_checks_a_channel_the_same_way_for_every_tool():
    with pytest.raises(ValueError, match=r"--x: a channel name holds only"):
        _core.check_channel("--x", "A*")
    _core.check_channel("--x", "TTURT_STATE")


DANGEROUS = [  # (YAML, the field and the hint of its message)
    ("limits:\n  state_timeout: 100\n", "limits.state_timeout: must be in (0, 2] s (seconds: 100 ms is 0.1)"),
    ("limits:\n  setpoint_speed: 500\n", "limits.setpoint_speed: must be in (0, 2] m/s, or .inf for no limit"),
    ("limits:\n  setpoint_turn_rate: 30\n", "limits.setpoint_turn_rate: must be in (0, 3.14159"),
    ("controller:\n  max_thrust: 60000\n", "controller.max_thrust: must be at most 10 x the vehicle's rating (60 N"),
    ("controller:\n  max_thrust: 1e308\n", "controller.max_thrust: must be at most 10 x the vehicle's rating"),
    ("controller:\n  tilt_duration: 0.0006\n", "controller.tilt_duration: must be 0 (an instant servo, simulated) "
                                                "or in [0.05, 60] s (seconds: 600 ms is 0.6"),
]


@pytest.mark.parametrize("text, message", DANGEROUS)
def test_a_dangerous_setting_is_refused_with_a_hint_about_its_unit(text, message):
    assert message in error_of(text)


@pytest.mark.parametrize("text", [
    "limits:\n  state_timeout: 2\n", "limits:\n  setpoint_speed: 2\n", "limits:\n  setpoint_speed: .inf\n",
    "limits:\n  setpoint_turn_rate: .inf\n", "controller:\n  max_thrust: 600\n", "controller:\n  tilt_duration: 0.05\n",
    "controller:\n  tilt_duration: 0\n",
    # the rating is the vehicle's: a stronger vehicle may command more
    "vehicle:\n  thrusters: {max_thrust: 200, time_constant: 0.1, deadband: 0}\ncontroller:\n  max_thrust: 2000\n",
])
def test_the_edges_of_the_plausible_ranges_are_taken(text):
    _node.parse_controller_config(text, "ok.yaml")


@pytest.mark.slow  # processes of their own
@pytest.mark.parametrize("text, message", [DANGEROUS[0], ('channels:\n  state: "TTURT("\n', "channels.state")])
def test_tturt_config_check_refuses_them_with_exit_2(tmp_path, text, message):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    proc = tturt_cli("config", "check", path, timeout=60)
    assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr


@pytest.mark.slow  # it starts the daemons
def test_both_daemons_refuse_them_with_exit_2(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text('channels:\n  thrust: "TTURT("\n')
    runs = {
        "tturt-controller --config": ([str(executable("tturt-controller")), "--config", str(path)], "channels.thrust"),
        "tturt-controller limits": ([str(executable("tturt-controller")), "--config", str(tmp_path / "l.yaml")],
                                    "limits.state_timeout"),
        "tturt-sim --thrust-channel": ([str(executable("tturt-sim")), "--thrust-channel", "TT("], "--thrust-channel"),
        "tturt-sim --state-channel": ([str(executable("tturt-sim")), "--state-channel", "S" * 64], "--state-channel"),
    }
    (tmp_path / "l.yaml").write_text(DANGEROUS[0][0])
    for what, (argv, field) in runs.items():
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=10)
        assert proc.returncode == 2 and field in proc.stderr, (what, proc.returncode, proc.stderr)


@pytest.mark.parametrize("name", ["loadall-hang.yaml", "stray-comma.yaml"])
def test_yaml_that_stalls_yaml_cpps_loadall_is_refused_at_once(name):
    # yaml-cpp's LoadAll loops for ever on these (issue 1040), filling memory with null
    # documents: `tturt config check` on the 125-byte file found by fuzz_yaml never ended.
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "fuzz" / "yaml" / name).read_text()
    for read in (lambda: _node.parse_controller_config(text, "f.yaml"), lambda: _core.load_scenario(text, "f.yaml")):
        with pytest.raises(ValueError, match=r"f.yaml:1: not valid YAML: the parser cannot read on from line 1"):
            read()


@pytest.mark.parametrize("text", [
    "controller:\n  gains: " + "[" * 600 + "]" * 600 + "\n",                      # flow
    "controller:\n" + "".join("  " * i + "k:\n" for i in range(2, 600)),         # block
    "a: " + "{b: " * 100_000 + "1" + "}" * 100_000 + "\n",                        # 400 kB of it
])
def test_yaml_nested_past_the_readers_depth_is_refused_saying_so(text):
    # yaml-cpp stops at 500 levels (its depth guard, not a stack overflow), but says "bad file".
    for read in (lambda: _node.parse_controller_config(text, "f.yaml"), lambda: _core.load_scenario(text, "f.yaml")):
        with pytest.raises(ValueError, match=r"f.yaml:\d+: not valid YAML: nested deeper than the reader's 500 levels"):
            read()


def test_the_controller_reads_a_scenario_file_as_tturt_sil_gives_it_to_the_daemon(tmp_path):
    import tturt
    from tturt.vehicle.sil import SilOptions

    path = tturt.RunSpec(vehicle="tturt-long", tilt_duration=1.5, switching_policy="rate-gate",
                         policy_options={"gate": 0.3}, gains="robust").save(tmp_path / "run.yaml")
    config = _node.load_controller_config(str(path))  # tturt-controller --config run.yaml; config check too
    sil = _node.parse_controller_config(SilOptions(scenario=str(path)).scenario_files()[1], "sil.yaml")
    assert config.switching_policy == sil.switching_policy == "rate-gate"
    assert config.policy_options["gate"] == sil.policy_options["gate"] == 0.3
    assert config.tilt_duration == sil.tilt_duration == 1.5 and config.max_thrust == sil.max_thrust == 60.0
    assert config.model.to_dict() == sil.model.to_dict() and config.model.length == 0.9
    assert list(config.kp) == list(sil.kp) and list(config.controller.gains.kd) == list(sil.controller.gains.kd)
    # a bad value in the scenario names the file and the field
    path.write_text(path.read_text().replace("tilt_duration: 1.5", "tilt_duration: -1", 1))
    with pytest.raises(ValueError, match=r"run.yaml:\d+: .*tilt_duration"):
        _node.load_controller_config(str(path))
