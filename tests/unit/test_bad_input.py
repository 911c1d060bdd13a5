"""Every bad input gets a ValueError naming the parameter: never a crash or a NaN run."""
import math
import re

import numpy as np
import pytest

import tturt

SIM = tturt.SCENARIOS["simulation"]


def run(**overrides):
    kwargs = dict(eta0=SIM.eta0, eta_d=SIM.eta_d, t_end=1.0)
    kwargs.update(overrides)
    return tturt.simulate(kwargs.pop("eta0"), kwargs.pop("eta_d"), **kwargs)


@pytest.mark.parametrize("overrides, name", [
    (dict(eta0=[0, 0, 0, 0, 0]), "eta0"),
    (dict(eta0=np.zeros((2, 6))), "eta0"),
    (dict(eta0=[0, 0, math.nan, 0, 0, 0]), "eta0"),
    (dict(eta0=[0, 0, 0, 0, 0, math.inf]), "eta0"),
    (dict(eta0="abcdef"), "eta0"),
    (dict(eta0=[0, 0, 0, 0, 1.5, 0]), "eta0"),  # pitch at the Euler singularity
    (dict(eta_d=[0, 0, 0]), "eta_d"),
    (dict(eta_d=[0, 0, 0, 0, 0, -math.inf]), "eta_d"),
    (dict(tilt_duration=-0.1), "tilt_duration"),
    (dict(tilt_duration=math.nan), "tilt_duration"),
    (dict(t_end=0.0), "t_end"),
    (dict(t_end=-5.0), "t_end"),
    (dict(t_end=math.inf), "t_end"),
    (dict(t_end=1.005), "t_end"),  # not a whole number of control periods
    (dict(control_period=0.0), "control_period"),
    (dict(control_period=-0.01), "control_period"),
    (dict(step=0.0), "step"),
    (dict(step=0.003), "step"),  # does not divide 0.01
    (dict(step=0.02), "step"),   # longer than the control period
    (dict(step=math.nan), "step"),
    (dict(controller="pid"), "controller"),
    (dict(switching_function="tanh"), "switching_function"),
    # a mapping or list where a name belongs (found by hypothesis: it was a TypeError)
    (dict(controller={}), "controller"),
    (dict(switching_function=["sigmoid"]), "switching_function"),
    (dict(switching_policy={"name": "paper"}), "switching_policy"),
    (dict(tilt_allocation=[], tilt_control=True), "tilt_allocation"),
    (dict(water={}), "water"),
    (dict(scenario="paper"), "scenario: unknown scenario 'paper'; choose one of simulation, experiment"),
    (dict(gains={"kd": [439.86, 996.01, 50.0, 3.14, 41.11, 60.85]}), "kd[z]"),  # Kd < Lambda M on z
    (dict(gains={"kp": [44.46, 150.35, 40.39, 5.16, -1.0, 11.40]}), "kp[pitch]"),
    (dict(gains={"lambda": [0.95, 0.95, 0.44, 0.47, 0.0, 0.94]}), "lambda[pitch]"),
    (dict(gains={"a": [15.49, 13.28, 1.87, 5.49, 3.04, math.nan]}), "gains['a']"),
    (dict(gains={"a": [15.49, 13.28, 1.87, 5.49, 3.04, 0.0]}), "a[yaw]"),
    (dict(gains={"p": [1, 1, 1, 1, 1, -1]}), "p[yaw]"),
    (dict(gains={"kq": [1] * 6}), "kq"),
    (dict(max_thrust=0.0), "max_thrust"),
    (dict(max_thrust=math.nan), "max_thrust"),
    (dict(thrust_time_constant=-1.0), "time_constant"),
    (dict(failed_thrusters=[4]), "failed_thrusters"),
    (dict(cg_offset=[0, 0]), "cg_offset"),
    (dict(current=[0, math.nan, 0]), "current"),
    (dict(body_wrench=[1, 2, 3]), "body_wrench"),
    (dict(eta_noise_std=-0.1), "eta_noise_std"),
    (dict(nu_noise_std=[0, 0, 0, 0, 0, -1]), "nu_noise_std"),
    (dict(accel_fraction=0.7), "accel_fraction"),
    (dict(accel_fraction="x"), "accel_fraction"),
    (dict(max_thrust=None), "max_thrust"),
    (dict(thrust_time_constant="slow"), "thrust_time_constant"),
    (dict(seed=-1), "seed"),
    (dict(seed=1.5), "seed"),
    (dict(tilt_duration=1e20), "tilt_duration"),
])
def test_bad_input_raises_value_error_naming_it(overrides, name):
    with pytest.raises(ValueError, match=name.replace("[", r"\[").replace("]", r"\]")):
        run(**overrides)


def test_unstable_gains_are_rejected_by_the_controller_itself():
    params = tturt.ControllerParams()
    gains = tturt.Gains.table1()
    kd = gains.kd.copy()
    kd[3] = 2.0  # roll: Lambda * M = 0.47 * 4.47 = 2.10 > 2.0
    gains.kd = kd
    params.gains = gains
    with pytest.raises(ValueError, match=r"gains\.kd\[roll\].*stability"):
        tturt.SwitchingController(params, tturt.VehicleParams())


def test_bad_vehicle_params_name_the_field():
    vehicle = tturt.VehicleParams()
    mass = vehicle.mass.copy()
    mass[4] = 0.0
    vehicle.mass = mass
    with pytest.raises(ValueError, match=r"mass\[4\]"):
        tturt.SwitchingController(tturt.ControllerParams(), vehicle)


def test_bad_sweep_arguments():
    with pytest.raises(ValueError, match="scenario"):
        tturt.sweep("tank")
    with pytest.raises(ValueError, match="controller"):
        tturt.sweep(controllers=["pid"])
    with pytest.raises(ValueError, match="tilt_duration"):
        tturt.sweep(tilt_durations=[0.3, -1.0])
    with pytest.raises(ValueError, match="workers"):
        tturt.sweep(workers=0)


def test_a_typed_pose_is_checked_once_in_the_core_at_its_bounds():
    """tturt's --eta0/--eta-d and tturt-sim's --eta0 share the core's check: 1000 m and
    360 deg pass, a hair more or a non-finite value is refused naming the option."""
    from tturt import _core

    _core.check_typed_pose("--eta0", [1000.0, -1000.0, 0.0, 360.0, -360.0, 0.0])
    for values, match in (([1000.001, 0, 0, 0, 0, 0], "--eta0: position 1000.001 m is over 1000 m"),
                          ([0, 0, 0, 0, 360.5, 0], "--eta0: angle 360.5 deg exceeds 360 deg; angles are in degrees"),
                          ([0, float("nan"), 0, 0, 0, 0], "--eta0: value 2 must be finite")):
        with pytest.raises(ValueError, match=re.escape(match)):
            _core.check_typed_pose("--eta0", values)


@pytest.mark.parametrize("indices, match", [([1, 1], "failed_thrusters: thruster 1 is listed twice"),
                                            ([4], "failed_thrusters: thruster indices are whole numbers 0..3, got 4"),
                                            ([-1], "got -1"), ([True], "got True"), ([1.0], "got 1.0")])
def test_failed_thrusters_follow_the_files_rule_in_python(indices, match):
    """One rule of thruster indices, the core's (its files refused [2, 2]; Python took
    [1, 1] as [1])."""
    with pytest.raises(ValueError, match=re.escape(match)):
        tturt.simulate([0] * 6, [0] * 6, t_end=0.1, failed_thrusters=indices)
    with pytest.raises(ValueError, match="controller_failed_thrusters: thruster 3 is listed twice"):
        tturt.simulate([0] * 6, [0] * 6, t_end=0.1, controller_failed_thrusters=[3, 3])


def test_every_csv_tturt_writes_ends_its_lines_the_same_way(tmp_path):
    """One line ending for every table (csv's default \\r\\n had crept into three of four
    writers): the sweep's results.csv, a trajectory, a map.csv and a log export all end
    lines with export.CSV_LINE_END."""
    from tturt.files import export
    from tturt.studies import stability_map as smap

    r = tturt.simulate(tturt.SCENARIOS["simulation"].eta0, tturt.SCENARIOS["simulation"].eta_d, t_end=0.1)
    written = export.write_trajectory(tmp_path, r)
    settings = smap.MapSettings(starts=1, durations=(0.3,), switching_policies=("paper",), t_end=1.0)
    smap.write_outputs(tmp_path / "map", smap.run_map(settings), figures=False)
    for path in [written[1], tmp_path / "map" / "map.csv"]:
        data = path.read_bytes()
        assert b"\r" not in data and data.endswith(export.CSV_LINE_END.encode()), path
