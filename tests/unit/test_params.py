"""Parameter files: one description per struct (serialize.cpp) read and written as YAML,
the shipped vehicles, scenario files read by every tool, the registry of names."""
from __future__ import annotations

import json
import math
import pickle
import subprocess
from pathlib import Path

import numpy as np
import pytest

import tturt
from tturt import _core, _node
from tturt.model.scenarios import SCENARIOS
from tturt.model.library import VEHICLES, VEHICLES_DIR
from cli_helpers import tturt_cli

ROOT = Path(__file__).resolve().parents[2]
SIM = SCENARIOS["simulation"]


def daemon(name):
    from tturt.vehicle.daemons import executable

    return str(executable(name))


# --- the shipped vehicles --------------------------------------------------------

def test_the_shipped_tturt_file_is_the_papers_vehicle_and_round_trips():
    path = VEHICLES_DIR / "tturt.yaml"
    vehicle = _core.VehicleParams.from_file(str(path))
    assert vehicle == _core.VehicleParams()  # the C++ defaults are the paper's TTURT
    again = _core.VehicleParams.from_yaml(vehicle.to_yaml())  # load, dump, load
    assert again == vehicle and again.to_dict() == vehicle.to_dict()
    for field in ("mass", "quadratic_damping", "cg_offset"):
        np.testing.assert_array_equal(getattr(again, field), getattr(vehicle, field))
    assert (again.width, again.length, again.dry_mass, again.gravity) == (0.326, 0.755, 57.1, 9.81)


def test_every_shipped_vehicle_round_trips_bit_for_bit_and_differs_from_tturt():
    assert set(VEHICLES) >= {"tturt", "tturt-long"}
    for name in VEHICLES:
        vehicle = tturt.model.library.load_vehicle(name)
        text = vehicle.to_yaml()
        assert _core.VehicleParams.from_yaml(text).to_yaml() == text
    long = tturt.model.library.load_vehicle("tturt-long")
    assert long != _core.VehicleParams() and long.length == 0.9 and long.width == 0.36


def test_awkward_numbers_round_trip_exactly():
    v = _core.VehicleParams()
    v.mass = [0.1 + 0.2, 1e-300, 123456789.123456789, 1 / 3, 2.0 ** -40, 7.0]
    v.cg_offset = [-0.0, 5e-324, -1e-5]
    again = _core.VehicleParams.from_yaml(v.to_yaml())
    assert list(again.mass) == list(v.mass) and list(again.cg_offset) == list(v.cg_offset)
    assert math.copysign(1.0, again.cg_offset[0]) == -1.0  # even the sign of zero


def test_structs_pickle_and_copy_through_their_description():
    import copy

    for value in (_core.VehicleParams(), _core.Scenario(), _core.Gains.table1(), _core.SimulationParams()):
        assert pickle.loads(pickle.dumps(value)) == value
        assert copy.deepcopy(value) == value
    s = _core.Scenario()
    s.controller.tilt_duration = 2.5
    assert pickle.loads(pickle.dumps(s)).controller.tilt_duration == 2.5


def test_the_second_vehicle_runs_in_simulate_and_differs_from_tturt():
    common = dict(eta0=SIM.eta0, eta_d=SIM.eta_d, t_end=60.0, switching_policy="rate-gate", tilt_duration=1.2)
    long = tturt.simulate(**common, vehicle="tturt-long")
    base = tturt.simulate(**common)
    assert long.converged and base.converged
    assert long.mean_error_norm != base.mean_error_norm  # the vehicle really changed
    assert long.spec.scenario_of().vehicle.length == 0.9
    path = VEHICLES_DIR / "tturt-long.yaml"
    by_file = tturt.simulate(**common, vehicle=str(path))
    assert by_file.metrics() == long.metrics()
    as_mapping = tturt.simulate(**common, vehicle=_core.VehicleParams.from_file(str(path)).to_dict())
    assert as_mapping.metrics() == long.metrics()


def test_a_vehicle_file_describes_its_thrusters_and_real_water_takes_them(tmp_path):
    """TTURT's file rates its thrusters (60 N, 0.15 s, no deadband); still water keeps the
    plant ideal (the paper's tables), realistic water and real-thrusters take the vehicle's."""
    tturt_file = tturt.model.library.load_vehicle("tturt")
    assert (tturt_file.thrusters.max_thrust, tturt_file.thrusters.time_constant, tturt_file.thrusters.deadband) == \
        (60.0, 0.15, 0.0)
    assert tturt.model.library.load_vehicle("tturt-long").thrusters.deadband == 0.5
    weak = {**_core.VehicleParams().to_dict(), "thrusters": {"max_thrust": 25.0, "time_constant": 0.3, "deadband": 1.5}}
    common = dict(eta0=SIM.eta0, eta_d=SIM.eta_d, t_end=2.0, seed=3)
    still = tturt.simulate(**common, vehicle=weak)
    assert math.isinf(still.spec.max_thrust) and still.spec.thrust_deadband == 0.0  # ideal unless told
    for water in ("realistic", "real-thrusters"):
        spec = tturt.simulate(**common, vehicle=weak, water=water).spec
        assert (spec.max_thrust, spec.thrust_time_constant, spec.thrust_deadband) == (25.0, 0.3, 1.5), water
    spec = tturt.simulate(**common, water="realistic").spec  # the default vehicle: TTURT's
    assert (spec.max_thrust, spec.thrust_time_constant, spec.thrust_deadband) == (60.0, 0.15, 0.0)
    given = tturt.simulate(**common, vehicle=weak, water="realistic", max_thrust=40.0).spec
    assert given.max_thrust == 40.0 and given.thrust_deadband == 1.5  # what is given stays given
    # The spec reruns it: the deadband is in the scenario file.
    path = tmp_path / "run.yaml"
    tturt.simulate(**common, vehicle=weak, water="realistic").spec.save(path)
    assert "deadband: 1.5" in path.read_text()


@pytest.mark.parametrize("rating, field", [
    ("{max_thrust: 60, time_constant: 0.15, deadband: -1}", "thrusters.deadband"),
    ("{max_thrust: 60, time_constant: 0.15, deadband: 60}", "thrusters.deadband"),
    ("{max_thrust: 0, time_constant: 0.15, deadband: 0}", "thrusters.max_thrust"),
    ("{max_thrust: 60, time_constant: -0.1, deadband: 0}", "thrusters.time_constant"),
    ("{max_thrust: 60, lag: 0.1}", "thrusters.lag"),
])
def test_a_bad_thruster_rating_is_refused_with_file_line_and_key(tmp_path, rating, field):
    path = tmp_path / "boat.yaml"
    path.write_text((VEHICLES_DIR / "tturt.yaml").read_text().split("\nthrusters:")[0] + f"\nthrusters: {rating}\n")
    with pytest.raises(ValueError) as info:
        tturt.model.library.load_vehicle(str(path))
    assert "boat.yaml:" in str(info.value) and field in str(info.value), str(info.value)


def test_a_bad_vehicle_file_names_the_line_of_the_bad_field(tmp_path):
    """It named the field alone ("vehicle.width: must be > 0"): the file was read, then checked."""
    path = tmp_path / "boat.yaml"
    text = (VEHICLES_DIR / "tturt.yaml").read_text()
    path.write_text(text.replace("width: 0.326", "width: -1"))
    line = 1 + text.split("width: 0.326")[0].count("\n")
    with pytest.raises(ValueError) as info:
        tturt.model.library.load_vehicle(str(path))
    assert str(info.value) == f"vehicle: {path}:{line}: width: must be > 0, got -1"


def test_the_deadband_zeroes_small_commands_only():
    f = np.array([0.4, -0.6, 2.0, -0.49])
    np.testing.assert_array_equal(_core.apply_deadband(f, 0.5), [0.0, -0.6, 2.0, 0.0])
    np.testing.assert_array_equal(_core.apply_deadband(f, 0.0), f)
    with pytest.raises(ValueError, match="thrust_deadband"):
        tturt.simulate(SIM.eta0, SIM.eta_d, t_end=1.0, thrust_deadband=-1.0)


@pytest.mark.slow
def test_the_second_vehicle_runs_in_simulate_and_sweep_on_the_command_line(tmp_path):
    proc = tturt_cli("simulate", "--vehicle", "tturt-long", "--switching-policy", "rate-gate", "--plot", "",
                     "--write-spec", tmp_path / "run.yaml")
    assert proc.returncode == 0, proc.stderr
    assert "length: 0.9" in (tmp_path / "run.yaml").read_text()
    proc = tturt_cli("sweep", "--vehicle", "tturt-long", "--durations", "0.6", "1.5", "--quiet",
                     "--variants", "pdsmc/rate-gate/tuned")
    assert proc.returncode == 0, proc.stderr
    assert "vehicle tturt-long" in proc.stdout and proc.stdout.count(" yes ") == 2, proc.stdout
    proc = tturt_cli("simulate", "--vehicle", "submarine", "--plot", "")
    assert proc.returncode == 2 and "no shipped vehicle 'submarine'" in proc.stderr


# --- scenario files --------------------------------------------------------------

def test_a_scenario_file_is_a_run_specification(tmp_path):
    spec = tturt.RunSpec(tilt_duration=1.5, switching_policy="predictive", policy_options={"horizon": 2.0},
                         gains="tuned", current=[0.05, 0, 0], t_end=30.0)
    path = spec.save(tmp_path / "s.yaml")
    scenario = tturt.run.simulation.load_scenario(path)
    assert scenario.controller.policy.option("horizon") == 2.0 and scenario.simulation.t_end == 30.0
    assert tturt.RunSpec.load(path).run().metrics() == spec.run().metrics()
    assert tturt.simulate(scenario=path).metrics() == spec.run().metrics()
    assert tturt.simulate(scenario=scenario).metrics() == spec.run().metrics()


@pytest.mark.slow
def test_simulate_reads_a_scenario_file_and_options_given_override_it(tmp_path):
    path = tmp_path / "s.yaml"
    tturt.RunSpec(tilt_duration=1.5, t_end=20.0).save(path)
    proc = tturt_cli("simulate", "--scenario", path, "--plot", "", "--json", tmp_path / "out.json")
    assert proc.returncode in (0, 3), proc.stderr
    run = json.loads((tmp_path / "out.json").read_text())
    assert run["scenario"]["controller"]["tilt_duration"] == 1.5 and "tilt_duration" not in run
    proc = tturt_cli("simulate", "--scenario", path, "--tilt-duration", "0.6", "--plot", "",
                     "--write-spec", tmp_path / "again.yaml")
    again = tturt.run.simulation.load_scenario(tmp_path / "again.yaml")
    assert again.controller.tilt_duration == 0.6 and again.plant.servo.tilt_duration == 0.6
    assert again.simulation.t_end == 20.0  # kept from the file


@pytest.mark.parametrize("text, message", [
    ("controller:\n  tilt_duration: fast\n", "s.yaml:2: controller.tilt_duration: expected a number"),
    ("plant:\n  servo:\n    tilt_duraton: 1\n", "s.yaml:3: plant.servo.tilt_duraton: unknown key (did you mean "
     "tilt_duration?); plant.servo has tilt_duration, accel_fraction"),
    ("eta0: [0, 0, 0, 30, 0, 0]\n", "s.yaml:1: eta0[3]: 30 rad is more than a full turn"),
    ("simulation:\n  t_end: 10\n  t_end: 20\n", "s.yaml:3: simulation.t_end: duplicate key (first at line 2)"),
    ("vehicle: nothere.yaml\n", "vehicle: file"),
    ("vehicle:\n  mass: [1, 2, 3]\n", "s.yaml:2: vehicle.mass: expected a list of 6 numbers, got a list of 3"),
    ("controller:\n  policy: {name: rate-gate, horizon: 2}\n", "is not an option of policy 'rate-gate'"),
    ("simulation:\n  step: 0.003\n", "simulation.step (control_period / step): must be a whole multiple"),
    ("vehicle:\n  mass: [-1, 1, 1, 1, 1, 1]\n", "s.yaml:2: vehicle.mass[0]: must be > 0"),
    ("t_end: 5\n", "s.yaml:1: t_end: unknown key"),  # simulate's flat name: the file nests it
])
def test_bad_scenario_files_name_the_file_line_and_key(tmp_path, text, message):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ValueError) as info:
        tturt.run.simulation.load_scenario(path)
    assert message in str(info.value)
    proc = tturt_cli("simulate", "--scenario", path, "--plot", "")
    assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.lcm
def test_tturt_sim_reads_the_scenario_file(tmp_path):
    path = tmp_path / "s.yaml"
    tturt.RunSpec(vehicle="tturt-long", current=[0.1, 0, 0]).save(path)
    proc = subprocess.run([daemon("tturt-sim"), "--config", str(path), "--duration", "0.2", "--quiet",
                           "--lcm-url", "udpm://239.255.76.67:7691?ttl=0"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    (tmp_path / "bad.yaml").write_text("plant:\n  thrusters:\n    time_constant: -1\n")
    proc = subprocess.run([daemon("tturt-sim"), "--config", str(tmp_path / "bad.yaml"), "--duration", "0.2"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "bad.yaml:3: plant.thrusters.time_constant" in proc.stderr
    proc = subprocess.run([daemon("tturt-sim"), "--vehicle", "tturt-long", "--duration", "0.2", "--quiet",
                           "--lcm-url", "udpm://239.255.76.67:7691?ttl=0"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr


def test_sil_gives_the_whole_scenario_to_both_daemons(tmp_path):
    from tturt.vehicle.sil import SilOptions

    path = tmp_path / "s.yaml"
    tturt.RunSpec(vehicle="tturt-long", switching_policy="rate-gate", tilt_duration=0.9, max_thrust=45.0,
                  control_period=0.005, current=[0.05, 0, 0]).save(path)
    scenario_text, config_text, summary = SilOptions(scenario=str(path)).scenario_files()
    sim = _core.Scenario.from_yaml(scenario_text)
    config = _node.parse_controller_config(config_text)
    assert sim.vehicle.length == 0.9 and config.model.length == 0.9  # both daemons: the same vehicle
    assert list(sim.plant.disturbance.current_ned) == [0.05, 0.0, 0.0] and sim.plant.servo.tilt_duration == 0.9
    assert config.switching_policy == "rate-gate" and config.tilt_duration == 0.9 and config.max_thrust == 45.0
    assert config.rate == 200.0 and summary["rate"] == 200.0  # 1 / control_period
    # A simulation's ideal thrusters (max_thrust inf) get the daemon's 60 N limit on the daemon.
    tturt.RunSpec(vehicle="tturt-long").save(path)
    _, config_text, summary = SilOptions(scenario=str(path)).scenario_files()
    assert _node.parse_controller_config(config_text).max_thrust == 60.0 == summary["max_thrust"]
    # The paper's scenarios keep the daemon's own controller (predictive, 60 N).
    _, config_text, summary = SilOptions(plant={"vehicle": "tturt-long"}).scenario_files()
    config = _node.parse_controller_config(config_text)
    assert config.switching_policy == "predictive" and config.max_thrust == 60.0 and config.model.length == 0.9


@pytest.mark.lcm
def test_the_second_vehicle_runs_in_sil():
    from tturt.vehicle.sil import SilOptions, run_sil

    from lcm_helpers import unique_url

    report = run_sil(SilOptions(duration=8.0, plant={"vehicle": "tturt-long"}, lcm_url=unique_url(), lockstep=True,
                                realtime=False))  # about the vehicle, not the clock
    assert report["vehicle"]["length"] == 0.9
    assert report["exit_codes"] == {"tturt-controller": 0, "tturt-sim": 0}
    assert report["messages"]["TTURT_STATE"] > 400 and report["controller_ticks"] > 400
    assert report["final_thrust_zero"]


# --- one registry, one reference -------------------------------------------------

def test_python_reads_the_names_from_the_core():
    names = _core.NAMES
    assert list(tturt.model.names.CONTROLLERS) == list(names["control_laws"]) == ["pd", "pdsmc"]
    assert list(tturt.model.names.SWITCHING_POLICIES) == list(names["switching_policies"])
    from tturt.vehicle import daemons, lcmlog, sil

    assert lcmlog.CHANNELS == names["channels"] and daemons.DEFAULT_LCM_URL == names["vehicle_url"]
    assert sil.SIL_LCM_URL == names["simulator_url"] and sil.SIL_PORTS[0] == names["sil_ports"][0]
    assert _node.default_controller_config().lcm_url == names["vehicle_url"]


def test_simulate_defaults_are_the_core_scenarios():
    """simulate()'s documented defaults are the core Scenario's: a run given every default
    explicitly is the run given none."""
    import inspect

    defaults = {n: p.default for n, p in inspect.signature(tturt.simulate).parameters.items()
                if n not in ("eta0", "eta_d", "scenario", "vehicle", "record_every", "progress")}
    explicit = tturt.RunSpec(eta0=SIM.eta0, eta_d=SIM.eta_d, **defaults)
    assert explicit.scenario_of() == tturt.RunSpec(eta0=SIM.eta0, eta_d=SIM.eta_d).scenario_of()


def test_docs_parameters_md_is_generated_from_the_descriptions():
    from tturt.vehicle.config import reference_markdown

    assert (ROOT / "docs" / "parameters.md").read_text() == reference_markdown(), \
        "regenerate it: tturt config reference > docs/parameters.md"


def test_the_shipped_config_template_is_what_the_daemon_writes():
    assert (ROOT / "config" / "controller.yaml").read_text() == \
        _node.format_controller_config(_node.default_controller_config())


def test_reprs_and_messages_print_numbers_in_their_shortest_form():
    assert repr(_core.VehicleParams()) == (
        "VehicleParams(mass=[96.3, 133.04, 168.57, 4.47, 9.26, 8.1], quadratic_damping=[34.55, 104.4, 146.5, 0.68, "
        "5.34, 3.07], width=0.326, length=0.755, dry_mass=57.1, gravity=9.81, cg_offset=[0, 0, 0], "
        "thrusters={max_thrust: 60, time_constant: 0.15, deadband: 0})")
    assert "max_thrust=inf" in repr(_core.ThrusterParams()) and "failed=[]" in repr(_core.ThrusterParams())
    with pytest.raises(ValueError) as info:
        tturt.simulate(SIM.eta0, SIM.eta_d, model_error={"mass": [-1.0, 1, 1, 1, 1, 1]})
    assert str(info.value) == "model_error['mass'] factors must be > 0, got [-1, 1, 1, 1, 1, 1]"
    with pytest.raises(ValueError) as info:
        tturt.simulate(SIM.eta0, SIM.eta_d, eta_noise_std=-1.0)
    assert str(info.value) == "eta_noise_std must be >= 0, got [-1]"
    with pytest.raises(ValueError) as info:
        tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=-1.0)
    assert str(info.value) == "tilt_duration must be finite and >= 0, got -1"


# --- found by a fresh-clone review -------------------------------------------------

def test_a_vehicle_file_is_held_by_content_so_an_edited_file_does_not_change_a_spec(tmp_path):
    path = tmp_path / "boat.yaml"
    path.write_text(tturt.model.library.load_vehicle("tturt-long").to_yaml())
    spec = tturt.RunSpec(vehicle=str(path), t_end=2.0)
    assert isinstance(spec.vehicle, dict) and spec.vehicle["length"] == 0.9
    key = spec.key()
    path.write_text(path.read_text().replace("length: 0.9", "length: 1.2"))
    assert tturt.RunSpec(vehicle=str(path), t_end=2.0).key() != key  # a new study, not a resumed one
    assert spec.scenario_of().vehicle.length == 0.9
    assert tturt.RunSpec(vehicle="tturt-long").vehicle == "tturt-long"  # shipped ones by name


@pytest.mark.slow
def test_a_long_metrics_only_run_is_not_refused_for_a_record_it_will_not_keep(tmp_path):
    spec = tturt.RunSpec(t_end=2e5)  # 2e7 ticks: a full record would need 3.7 GiB
    with pytest.raises(ValueError, match="would need"):
        spec.run(record_every=1)
    # Pitched over at once by a 3 kN m moment: the run is accepted, starts, and ends at its
    # divergence instead of simulating 2e5 s (25 s of wall time).
    proc = tturt_cli("simulate", "--t-end", "2e5", "--record-every", "0", "--plot", "", "--quiet",
                     "--body-wrench", "0", "0", "0", "0", "3000", "0", "--write-spec", tmp_path / "long.yaml")
    assert "would need" not in proc.stderr and proc.returncode == 3 and "diverged" in proc.stdout, proc.stderr


@pytest.mark.slow
def test_the_command_line_reads_run_specifications_of_tturt_0_1(tmp_path):
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"eta0": list(SIM.eta0), "eta_d": list(SIM.eta_d), "controller": "pd",
                               "tilt_duration": 0.3, "t_end": 20.0}))
    for option in ("--spec", "--scenario"):
        proc = tturt_cli("simulate", option, old, "--plot", "", "--json", tmp_path / "r.json")
        assert proc.returncode in (0, 3), proc.stderr
        assert json.loads((tmp_path / "r.json").read_text())["controller"] == "pd"
    proc = tturt_cli("sweep", "--scenario", old, "--durations", "0.3", "--quiet", "--variants", "pd")
    assert proc.returncode == 0, proc.stderr


def test_a_scenario_without_start_or_set_point_takes_the_papers(tmp_path):
    path = tmp_path / "min.yaml"
    path.write_text("controller: {law: pd}\n")
    scenario = tturt.run.simulation.load_scenario(path)
    assert list(scenario.eta0) == list(SIM.eta0) and list(scenario.eta_d) == list(SIM.eta_d)
    assert tturt.simulate(scenario=path, t_end=5.0).mean_error_norm > 1.0  # not a run from zero to zero


def test_overriding_the_policy_of_a_scenario_keeps_its_option_values(tmp_path):
    path = tturt.RunSpec(switching_policy="predictive", policy_options={"gate": 0.2}).save(tmp_path / "p.yaml")
    scenario = tturt.RunSpec(scenario=path, switching_policy="rate-gate").scenario_of()
    assert scenario.controller.policy.option("gate") == 0.2


def test_a_map_over_a_scenario_keeps_its_gains_and_length_unless_given(tmp_path):
    from tturt import cli
    from tturt.studies import stability_map
    from tturt.cli import map as cli_map

    gains = {"kp": [2 * k for k in _core.Gains.table1().kp]}
    path = tturt.RunSpec(gains=gains, t_end=30.0).save(tmp_path / "g.yaml")
    args = cli.build_parser().parse_args(["map", "--scenario", str(path), "--starts", "2", "--durations", "0.6",
                                          "--out", str(tmp_path / "m")])
    settings = cli_map.settings_from_args(args).checked()
    spec = stability_map.make_specs(settings, stability_map.make_starts(settings)[0])[("pdsmc", "paper", 0.6)][0]
    assert settings.t_end == 30.0 and settings.gains == stability_map.SCENARIO_GAINS
    assert list(spec.scenario_of().controller.gains.kp) == gains["kp"]


@pytest.mark.slow
def test_scenario_readers_give_a_toml_file_its_hint(tmp_path):
    path = tmp_path / "old.toml"
    path.write_text("[loop]\nrate = 100\n")
    with pytest.raises(ValueError, match="a TOML file; parameter files are YAML"):
        tturt.run.simulation.load_scenario(path)
    proc = subprocess.run([daemon("tturt-sim"), "--config", str(path), "--duration", "0.1"], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2 and "a TOML file" in proc.stderr


def test_python_takes_the_papers_scenarios_by_name():
    assert tturt.simulate(scenario="experiment", t_end=2.0).spec.scenario_of().vehicle.cg_offset[2] == 0.01


def test_one_bound_for_the_tilt_gate_and_the_cg_offset_wherever_they_are_read(tmp_path):
    with pytest.raises(ValueError, match="max_tilt_error must be in|max_tilt_error: must be in"):
        tturt.simulate(SIM.eta0, SIM.eta_d, max_tilt_error=5.0)
    path = tmp_path / "cg.yaml"
    path.write_text("vehicle:\n  cg_offset: [5, 0, 0]\n")
    with pytest.raises(ValueError, match="cg.yaml:2: vehicle.cg_offset\\[0\\]: must be within the vehicle's size"):
        tturt.run.simulation.load_scenario(path)
    with pytest.raises(ValueError, match="eta_d"):
        tturt.simulate(SIM.eta0, [0, 0, 0, 0, math.radians(90), 0])


@pytest.mark.lcm
def test_a_diverging_sil_is_a_result_with_exit_3_not_a_process_failure(tmp_path):
    from lcm_helpers import unique_url

    path = tturt.RunSpec(eta0=[0.0] * 6, body_wrench=[0, 0, 0, 0, 2000.0, 0]).save(tmp_path / "tumble.yaml")  # past 85 deg of pitch
    proc = tturt_cli("sil", "--scenario", path, "--duration", "8", "--quiet", "--no-realtime", "--lcm-url", unique_url(),
                     "--json", tmp_path / "r.json")
    assert proc.returncode == 3, proc.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["diverged_at"] is not None and not report["converged"]
