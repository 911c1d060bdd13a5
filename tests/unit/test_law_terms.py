"""The law's disturbance-rejection terms (law.hpp): the observer, the restoring-force
feed-forward and the integral, the law registry, the danger override, the presets and
the realistic water, each against what it must do."""
import math

import numpy as np
import pytest

import tturt
from tturt import _core
from tturt.model.water import WATERS, cases
from tturt.model.library import PRESETS_DIR

H, V = tturt.Configuration.HORIZONTAL, tturt.Configuration.VERTICAL
DEG = math.pi / 180
LEVEL = [0.0] * 6


def offsets(result) -> np.ndarray:
    """The run's steady offsets (m, rad), as the core computes them over every tick."""
    return np.asarray(result.metrics()["steady_offset"])


def terms(**values):
    t = _core.LawTerms()
    for key, value in values.items():
        setattr(t, key, value)
    return t


def controller(policy="paper", **law_terms):
    params = _core.ControllerParams()
    params.policy = tturt.model.names.make_policy(policy, None)
    params.law_terms = terms(**law_terms)
    return _core.SwitchingController(params, _core.VehicleParams())


def closed_loop(control, plant_params, eta0, eta_d, seconds):
    """The controller against the plant at 100 Hz: the state and the controller's state."""
    plant = _core.Plant(plant_params)
    s = _core.PlantState()
    s.eta = np.asarray(eta0, dtype=float)
    state = _core.ControllerState()
    steps = 10
    for tick in range(int(round(seconds / 0.01))):
        t = tick * 0.01
        out = control.step(state, tick, s.eta, s.nu, np.asarray(eta_d, float), plant.tilt_angle(s, t))
        plant.command_tilt(s, out.alpha_command, t)
        plant.advance(s, out.thrust, tick * steps, steps, 0.001)
    return s, state


# --- the observer -------------------------------------------------------------------

def test_the_observer_estimates_a_constant_body_wrench_on_every_dof():
    wrench = np.array([6.0, -4.0, 3.0, 0.2, -0.3, 1.0])
    plant = _core.PlantParams()
    plant.disturbance.body_wrench = wrench
    _, state = closed_loop(controller(observer_bandwidth=2.0), plant, LEVEL, LEVEL, 15.0)
    # The model is the plant: the estimate converges to the wrench, actuated DOFs or not.
    np.testing.assert_allclose(state.law.disturbance, wrench, atol=0.02 * np.abs(wrench).max())


def test_without_the_observer_no_estimate_is_kept():
    plant = _core.PlantParams()
    plant.disturbance.body_wrench = np.array([6.0, 0, 0, 0, 0, 0])
    _, state = closed_loop(controller(), plant, LEVEL, LEVEL, 2.0)
    assert not state.law.started and np.all(state.law.disturbance == 0)


def test_the_observer_removes_the_offset_of_a_constant_wrench():
    wrench = [8.0, -5.0, 0.0, 0.0, 0.0, 1.5]
    kw = dict(eta0=LEVEL, eta_d=LEVEL, body_wrench=wrench, t_end=40.0, controller="pd")
    plain = tturt.simulate(**kw)
    observed = tturt.simulate(**kw, law_terms={"observer_bandwidth": 1.0})
    off_plain = offsets(plain)
    off_obs = offsets(observed)
    # PD alone leaves about F / Kp: 8 / 44.46 = 18 cm in x; the observer cancels it.
    assert off_plain[0] > 0.1 and off_plain[5] > 5 * DEG
    assert off_obs[0] < 0.005 and off_obs[1] < 0.005 and off_obs[5] < 0.2 * DEG


# --- restoring-force compensation ---------------------------------------------------

def test_restoring_compensation_removes_the_pitch_sag_of_a_bottom_heavy_hull():
    eta_d = [0.0, 0.0, 0.0, 0.0, 20 * DEG, 0.0]
    kw = dict(eta0=eta_d, eta_d=eta_d, cg_offset=[0.0, 0.0, 0.02], t_end=40.0)
    plain = tturt.simulate(**kw)
    compensated = tturt.simulate(**kw, law_terms={"restoring": True})
    sag = offsets(plain)[4]
    # W z_g sin(20 deg) / Kp_pitch = 560 * 0.02 * 0.34 / 43.43 = 5 deg without it.
    assert sag > 3 * DEG
    assert offsets(compensated)[4] < 0.1 * DEG


def test_restoring_compensation_is_g_of_the_controllers_model_on_the_active_dofs():
    model = _core.VehicleParams()
    model.cg_offset = np.array([0.0, 0.0, 0.01])
    params = _core.ControllerParams()
    params.law_terms = terms(restoring=True)
    control = _core.SwitchingController(params, model)
    eta = np.array([0, 0, 0, 10 * DEG, -15 * DEG, 0])
    state = _core.ControllerState()
    state.configuration = V
    eta_d = eta + np.array([0, 0, 0.05, 0, 0, 0])  # the vertical half's error is the larger
    out = control.step(state, 0, eta, np.zeros(6), eta_d, math.pi / 2)
    g = _core.restoring(model, eta)
    # tau_eta = J^-T g on z, roll, pitch; J^T tau_eta gives back g's body moments there.
    j = _core.jacobian(eta)
    assert out.tau_eta[0] == out.tau_eta[1] == out.tau_eta[5] == 0
    assert not out.tilting
    # No angle error: roll and pitch's tau_eta is the compensation alone, J^-T g's rows.
    np.testing.assert_allclose(out.tau_eta[[3, 4]], np.linalg.solve(j.T, g)[[3, 4]], rtol=1e-12, atol=1e-14)
    assert abs(out.tau_eta[3]) > 0.1 and abs(out.tau_eta[4]) > 0.1


# --- the integral -------------------------------------------------------------------

def test_the_integral_accumulates_on_active_dofs_only_and_is_clamped():
    control = controller(integral_rate=0.5, integral_force_limit=0.3)
    eta = np.zeros(6)
    eta_d = np.array([0.01, 0, 0.02, 0, 0, 0])  # x (horizontal) and z (vertical) off, horizontal wins? no: z
    state = _core.ControllerState()
    state.configuration = H
    eta_d = np.array([0.05, 0, 0.02, 0, 0, 0])  # H = 0.5 >= V = 0.2: stays horizontal
    control.step(state, 0, eta, np.zeros(6), eta_d, 0.0)
    kp = _core.Gains().kp
    assert state.law.integral[0] == pytest.approx(0.01 * 0.5 * kp[0] * 0.05)
    assert state.law.integral[2] == 0.0  # z is the vertical half's: frozen
    for tick in range(1, 3000):
        control.step(state, tick, eta, np.zeros(6), eta_d, 0.0)
    assert state.law.integral[0] == pytest.approx(0.3)  # clamped at the limit


def test_the_integral_is_frozen_during_a_tilt():
    control = controller(integral_rate=0.5)
    eta = np.zeros(6)
    state = _core.ControllerState()
    eta_d = np.array([0.05, 0, 0, 0, 0, 0])
    for tick in range(10):
        control.step(state, tick, eta, np.zeros(6), eta_d, 0.0)
    before = np.array(state.law.integral)
    eta_d_v = np.array([0.05, 0, 0.3, 0, 0, 0])  # V = 3 > H = 0.5: the paper's rule tilts
    out = control.step(state, 10, eta, np.zeros(6), eta_d_v, 0.0)
    assert out.tilting
    for tick in range(11, 40):
        assert control.step(state, tick, eta, np.zeros(6), eta_d_v, 0.0).tilting
        np.testing.assert_array_equal(state.law.integral, before)


def test_the_integral_removes_the_offset_of_a_constant_wrench():
    wrench = [8.0, -5.0, 0.0, 0.0, 0.0, 1.0]
    r = tturt.simulate(LEVEL, LEVEL, body_wrench=wrench, t_end=60.0, law_terms={"integral_rate": 0.3})
    off = offsets(r)
    assert off[0] < 0.01 and off[1] < 0.01 and off[5] < 0.5 * DEG


# --- rollouts carry the estimate --------------------------------------------------------

def test_the_plants_step_with_a_wrench_is_the_step_of_a_plant_with_that_disturbance():
    wrench = np.array([3.0, -2.0, 1.0, 0.1, -0.2, 0.5])
    pushed = _core.PlantParams()
    pushed.disturbance.body_wrench = wrench
    a, b = _core.Plant(_core.PlantParams()), _core.Plant(pushed)
    sa, sb = _core.PlantState(), _core.PlantState()
    f = np.array([10.0, -5.0, 3.0, 2.0])
    for k in range(50):
        a.step(sa, f, k * 1e-3, 1e-3, wrench)
        b.step(sb, f, k * 1e-3, 1e-3)
    np.testing.assert_array_equal(sa.eta, sb.eta)
    np.testing.assert_array_equal(sa.nu, sb.nu)


# --- the danger override --------------------------------------------------------------

def _first_tick(policy: str, danger: float, eta, nu, eta_d, tilt_duration: float = 0.6):
    params = _core.ControllerParams()
    params.tilt_duration = tilt_duration
    params.policy = tturt.model.names.make_policy(policy, {"danger": danger})
    control = _core.SwitchingController(params, _core.VehicleParams())
    return control.step(_core.ControllerState(), 0, np.asarray(eta, float), np.asarray(nu, float),
                        np.asarray(eta_d, float), 0.0)


def test_the_danger_override_leaves_horizontal_when_pitch_runs_away_over_one_tilt():
    # x coasting at 0.5 m/s and 4 references off: the rate gate holds horizontal. Pitch is
    # 5 deg off (0.5 references) and grows at 20 deg/s: 0.5 + 2 x 0.6 = 1.7 references
    # projected over a 0.6 s tilt.
    deg = np.pi / 180
    eta, eta_d = [0, 0, 0, 0, 5 * deg, 0], [0.4, 0, 0, 0, 0, 0]
    nu = [0.5, 0, 0, 0, 20 * deg, 0]
    for danger, leaves in ((0.0, False), (1.5, True), (1.9, False)):
        assert _first_tick("rate-gate", danger, eta, nu, eta_d).tilting is leaves, danger
    # The projection is over the controller's own tilt: 0.5 + 2 x 1.5 = 3.5 at 1.5 s.
    assert _first_tick("rate-gate", 3.0, eta, nu, eta_d, tilt_duration=1.5).tilting
    assert not _first_tick("rate-gate", 3.0, eta, nu, eta_d, tilt_duration=0.6).tilting


def test_the_danger_override_ignores_what_does_not_run_away():
    deg = np.pi / 180
    eta_d = [0.4, 0, 0, 0, 0, 0]
    # pitch 50 deg off, at rest or coming back: a far set point, not a capsize
    for pitch_rate in (0.0, -20 * deg):
        out = _first_tick("rate-gate", 1.0, [0, 0, 0, 0, 50 * deg, 0], [0.5, 0, 0, 0, pitch_rate, 0], eta_d)
        assert not out.tilting, pitch_rate
    # z running away does not capsize: the rule's business, whatever its size
    out = _first_tick("rate-gate", 1.0, [0, 0, 0, 0, 0, 0], [0.5, 0, -0.3, 0, 0, 0], [0.4, 0, 0.6, 0, 0, 0])
    assert not out.tilting
    # in the vertical configuration roll and pitch are held: nothing to leave for
    params = _core.ControllerParams()
    params.policy = tturt.model.names.make_policy("rate-gate", {"danger": 1.0})
    control = _core.SwitchingController(params, _core.VehicleParams())
    state = _core.ControllerState()
    state.configuration = _core.Configuration.VERTICAL
    out = control.step(state, 0, np.array([0, 0, 0, 0, 30 * deg, 0]), np.array([0, 0, 0.05, 0, 20 * deg, 0]),
                       np.array([0, 0, 0.5, 0, 0, 0]), np.pi / 2)
    assert not out.tilting and out.configuration == _core.Configuration.VERTICAL


def test_the_danger_override_is_an_option_of_every_policy_that_may_hold_the_worse_half():
    # The paper's rule never holds the half with the larger error: it needs no override.
    for name, entry in tturt.model.names.SWITCHING_POLICIES.items():
        assert ("danger" in [o["name"] for o in entry["options"]]) is (name != "paper"), name


# --- the registry of laws ------------------------------------------------------------

def test_the_law_registry_is_the_one_name_table():
    laws = _core.laws()
    assert [law["name"] for law in laws] == list(_core.NAMES["control_laws"])
    assert {law["name"]: law["display"] for law in laws} == {"pd": "PD", "pdsmc": "PD-SMC"}
    for law in laws:
        assert set(law["terms"]) <= set(tturt.model.names.LAW_TERMS)


@pytest.mark.parametrize("value, why", [(-1.0, ">= 0"), (math.nan, "NaN"), (math.inf, "finite"), (50.0, "<= 20")])
def test_bad_observer_bandwidths_are_refused_naming_the_term(value, why):
    with pytest.raises(ValueError, match=f"law_terms.observer_bandwidth.*{why}"):
        tturt.simulate(LEVEL, LEVEL, t_end=1.0, law_terms={"observer_bandwidth": value})


@pytest.mark.parametrize("key", ["integral_rate", "integral_force_limit", "integral_moment_limit"])
def test_negative_integral_terms_are_refused(key):
    with pytest.raises(ValueError, match=f"law_terms.{key}"):
        tturt.simulate(LEVEL, LEVEL, t_end=1.0, law_terms={key: -0.1})


def test_unknown_law_terms_are_refused_listing_them():
    with pytest.raises(ValueError, match="law_terms.integral: unknown law term; the terms: integral_rate"):
        tturt.simulate(LEVEL, LEVEL, t_end=1.0, law_terms={"integral": 1.0})


def test_a_bad_law_term_in_a_file_names_the_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("controller:\n  law_terms:\n    integral_rate: -1\n")
    with pytest.raises(ValueError, match=r"bad.yaml:3: controller.law_terms.integral_rate: must be >= 0"):
        tturt.simulate(scenario=str(path))


# --- presets and water ----------------------------------------------------------------

def test_presets_set_the_law_terms_and_policy_and_keep_the_hardware():
    r = tturt.simulate(LEVEL, LEVEL, t_end=1.0, preset="real-water-tilt-control", tilt_duration=1.5,
                       max_thrust=60.0)
    c = r.spec.scenario_of().controller
    assert c.tilt_control and c.law_terms.observer_bandwidth > 0 and c.continuous_tilt
    assert c.policy.kind == _core.SwitchingPolicy.PREDICTIVE and c.policy.option("rollout_step") == 0.02  # the planner
    assert c.tilt_duration == 1.5 and c.max_thrust == 60.0
    # An option given besides the preset overrides it.
    r = tturt.simulate(LEVEL, LEVEL, t_end=1.0, preset="real-water", switching_policy="rate-gate")
    assert r.spec.scenario_of().controller.policy.kind == _core.SwitchingPolicy.RATE_GATE


def test_a_scenario_names_a_preset_as_its_controller(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("controller: real-water\n")
    c = tturt.RunSpec.load(path).scenario_of().controller
    assert c.policy.kind == _core.SwitchingPolicy.PREDICTIVE and c.law_terms.observer_bandwidth == 1.0


PRESET_WITH_OVERRIDES = """controller:
  preset: real-water-tilt-control
  max_thrust: 50
  gains:
    kp: [1, 2, 3, 4, 5, 6]
  law_terms:
    integral_rate: 0.25
"""


def check_preset_with_overrides(c):
    preset = tturt.model.library.load_preset("real-water-tilt-control")
    assert c.max_thrust == 50 and list(c.gains.kp) == [1, 2, 3, 4, 5, 6] and c.law_terms.integral_rate == 0.25
    # Everything else is the preset's, nested mappings merged key by key.
    assert np.array_equal(c.gains.kd, preset.gains.kd) and np.array_equal(c.gains.p, preset.gains.p)
    assert c.law_terms.observer_bandwidth == preset.law_terms.observer_bandwidth == 1.0
    assert c.continuous_tilt and c.tilt_control


def test_a_controller_mapping_takes_a_preset_and_overrides_its_keys(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(PRESET_WITH_OVERRIDES)
    check_preset_with_overrides(tturt.RunSpec.load(path).scenario_of().controller)


def test_the_daemons_file_takes_a_preset_with_overrides(tmp_path):
    from tturt import _node

    check_preset_with_overrides(_node.parse_controller_config(PRESET_WITH_OVERRIDES, "c.yaml").controller)


@pytest.mark.parametrize("text, match", [
    ("controller:\n  preset: real-watr\n", r"c.yaml:2: controller.preset: .*'real-watr' is neither"),
    ("controller:\n  preset: [1]\n", r"c.yaml:2: controller.preset: expected the name of a preset"),
    ("controller:\n  preset: real-water\n  max_thrst: 3\n", r"c.yaml:3: controller.max_thrst: unknown key "
                                                             r"\(did you mean max_thrust\?\)"),
    ("controller:\n  preset: real-water\n  law_terms:\n    observer_bandwidth: -1\n",
     r"law_terms.observer_bandwidth")])
def test_a_bad_preset_or_override_is_refused_naming_file_line_and_key(text, match):
    from tturt import _node

    with pytest.raises(Exception, match=match):
        _node.parse_controller_config(text, "c.yaml")


def test_the_robust_gains_hold_with_real_thrusters_where_the_tuned_ones_diverge():
    """issue 15: the tuned set (tuned with ideal thrusters) fails with a 0.15 s lag; the
    robust set, tuned with 60 N, 0.15 s lag thrusters, holds in still water and with them
    (8 random cases of a seed the set was not tuned on; margins well inside the study's
    100 % and 2 %)."""
    def converged(water, gains):
        return sum(tturt.simulate(**c, water=water, gains=gains, switching_policy="predictive", tilt_duration=1.5,
                                  t_end=40.0, record_every=0).converged for c in cases(8, 31, "level"))

    assert converged("real-thrusters", "tuned") <= 2
    assert converged("real-thrusters", "robust") >= 7 and converged("still", "robust") >= 7


def test_a_sweep_under_a_preset_runs_its_own_variant_with_its_gains_and_claims_nothing_of_the_paper():
    from tturt.studies.sweep import PRESET_GAINS, sweep

    sim = tturt.SCENARIOS["simulation"]
    [own] = sweep(tilt_durations=[0.6], t_end=5.0, preset="real-water")
    assert own.case.variant == ("pdsmc", "predictive", PRESET_GAINS)
    direct = tturt.simulate(sim.eta0, sim.eta_d, tilt_duration=0.6, t_end=5.0, preset="real-water")
    assert own.result.metrics() == direct.metrics()
    # A variant naming no gains takes the preset's; one naming Table 1 takes those.
    mine, table1 = sweep(variants=[("pdsmc", "rate-gate"), ("pdsmc", "paper", "table1")], tilt_durations=[0.6],
                         t_end=5.0, preset="real-water-tilt-control")
    preset = tturt.model.library.load_preset("real-water-tilt-control")
    assert np.array_equal(mine.result.spec.scenario_of().controller.gains.kp, preset.gains.kp)
    assert not np.array_equal(table1.result.spec.scenario_of().controller.gains.kp, preset.gains.kp)
    assert table1.record()["paper_claim"] == "beyond the paper"  # the paper's rule, but not its law
    with pytest.raises(ValueError, match="gains 'preset' takes the preset's"):
        sweep(variants=[("pdsmc", "paper", PRESET_GAINS)], tilt_durations=[0.6], t_end=1.0)


@pytest.mark.parametrize("kwargs, match", [({"preset": "murky"}, "preset: unknown preset 'murky'"),
                                           ({"water": "murky"}, "water: unknown water 'murky'"),
                                           ({"preset": "/no/such.yaml"}, "preset: .*no/such.yaml")])
def test_unknown_presets_and_waters_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        tturt.simulate(LEVEL, LEVEL, t_end=1.0, **kwargs)


def test_realistic_water_draws_every_condition_from_the_seed_within_its_ranges():
    water = WATERS["realistic"]
    draws = [water.conditions(seed) for seed in range(200)]
    speeds = [math.hypot(*d["current"][:2]) for d in draws]
    assert min(speeds) >= 0.1 and max(speeds) <= 0.3 and max(speeds) - min(speeds) > 0.15
    assert all(0.005 <= d["cg_offset"][2] <= 0.02 and max(map(abs, d["cg_offset"][:2])) <= 0.001 for d in draws)
    assert all(0.8 <= f <= 1.2 for d in draws for f in d["model_error"]["mass"] + d["model_error"]["damping"])
    assert all(d["max_thrust"] == 60.0 and d["thrust_time_constant"] == 0.15 for d in draws)
    assert water.conditions(3) == water.conditions(3) and water.conditions(3) != water.conditions(4)


def test_water_applies_the_draw_where_no_argument_is_given_and_reruns_exactly():
    case = cases(1, 11)[0]
    r = tturt.simulate(**case, water="realistic", current=[0.0, 0.0, 0.0], t_end=5.0)
    scenario = r.spec.scenario_of()
    assert list(scenario.plant.disturbance.current_ned) == [0.0, 0.0, 0.0]  # given: kept
    assert scenario.plant.thrusters.max_thrust == 60.0 and scenario.vehicle.cg_offset[2] >= 0.005
    again = r.spec.run()
    np.testing.assert_array_equal(again.eta, r.eta)


def test_cases_draw_level_and_pitched_set_points():
    level, pitched = cases(20, 5, "level"), cases(20, 5, "pitched")
    assert all(c["eta_d"][3] == 0 and c["eta_d"][4] == 0 for c in level)
    assert all(abs(abs(c["eta_d"][4]) - 20 * DEG) < 1e-12 for c in pitched)
    with pytest.raises(ValueError, match="setpoints"):
        cases(1, 0, "upside-down")


# --- the closed loop in real water, a small set with margins (tools/study_real_water.py has the big one)

@pytest.mark.slow
def test_the_tilt_control_preset_beats_the_paper_in_realistic_water():
    work = cases(8, 20261220)
    def rate(duration, **opts):
        return sum(tturt.simulate(**c, water="realistic", tilt_duration=duration, record_every=0, **opts).converged
                   for c in work)
    # tools/study_real_water.py: 100 / 92 % against 32 / 6 % at 0.6 / 1.5 s over 50 cases.
    for duration in (0.6, 1.5):
        paper, preset = rate(duration), rate(duration, preset="real-water-tilt-control")
        assert preset >= 6 and preset >= paper + 3, (duration, paper, preset)


# --- continuous tilt -----------------------------------------------------------------

def continuous(tilt_control=True):
    params = _core.ControllerParams()
    params.continuous_tilt, params.tilt_control = True, tilt_control
    params.tilt_duration = 1.5
    return _core.SwitchingController(params, _core.VehicleParams())


def test_continuous_tilt_steps_towards_the_angle_that_makes_the_wrench():
    control = continuous()
    # z off by 3 references, x by 0.2: the vertical angle makes the larger part; the servo
    # is sent one 15 deg step that way, and (tilt control) x is pushed while it moves.
    state = _core.ControllerState()
    out = control.step(state, 0, np.zeros(6), np.zeros(6), np.array([0.02, 0, 0.3, 0, 0, 0]), 0.0)
    assert out.alpha_command == pytest.approx(15 * DEG) and out.tilting
    assert np.abs(out.thrust).max() > 0
    # Only x is off: the horizontal angle already makes it: no move.
    state = _core.ControllerState()
    out = control.step(state, 0, np.zeros(6), np.zeros(6), np.array([0.3, 0, 0, 0, 0, 0]), 0.0)
    assert out.alpha_command == 0.0 and not out.tilting and state.switches == 0
    # Arrived at 15 deg with z still off: the next step.
    state = _core.ControllerState()
    control.step(state, 0, np.zeros(6), np.zeros(6), np.array([0, 0, 0.3, 0, 0, 0]), 0.0)
    out = control.step(state, 30, np.zeros(6), np.zeros(6), np.array([0, 0, 0.3, 0, 0, 0]), 15 * DEG)
    assert out.alpha_command == pytest.approx(30 * DEG) and state.switches == 2


@pytest.mark.parametrize("rest_deg, small_to_deg, large_to_deg", [(45, 60, 30), (0, 15, 0)])
def test_continuous_tilt_serves_a_dof_far_off_before_one_the_hull_holds(rest_deg, small_to_deg, large_to_deg):
    # Pitch and yaw off in the ratio 1:2. Small (0.05 and 0.1 references at 45 deg) the
    # weights are per reference, roll and pitch 5x: the servo steps towards the vertical,
    # which makes pitch. Ten times larger, yaw (1 reference) outweighs pitch (0.5): the
    # servo steps towards the horizontal, which makes yaw, or stays there. Without the
    # error-grown weight the choice would not change with the size (the wrench keeps its
    # direction within 0.3 %). The margin (about 8 %) is Table 1's, the default gains.
    control = continuous()
    rest = rest_deg * DEG
    scale = 0.05 if rest_deg == 45 else 0.025
    for size, to in ((scale, small_to_deg), (10 * scale, large_to_deg)):
        state = _core.ControllerState()
        state.alpha_target = rest
        out = control.step(state, 0, np.zeros(6), np.zeros(6), np.array([0, 0, 0, 0, size, 2 * size]) * 10 * DEG, rest)
        assert out.alpha_command == pytest.approx(to * DEG), (size, out.alpha_command / DEG)


def test_continuous_tilt_without_tilt_control_keeps_the_thrust_off_while_the_servo_moves():
    control = continuous(tilt_control=False)
    state = _core.ControllerState()
    eta_d = np.array([0.02, 0, 0.3, 0, 0, 0])
    out = control.step(state, 0, np.zeros(6), np.zeros(6), eta_d, 0.0)
    assert out.tilting and np.all(out.thrust == 0)
    out = control.step(state, 1, np.zeros(6), np.zeros(6), eta_d, 7 * DEG)  # under way
    assert out.tilting and np.all(out.thrust == 0)
    out = control.step(state, 30, np.zeros(6), np.zeros(6), eta_d, 15 * DEG)  # arrived: sent on at once
    assert out.alpha_command == pytest.approx(30 * DEG) and np.all(out.thrust == 0)


def test_continuous_tilt_integrates_while_the_servo_rests_or_near_the_set_point_and_freezes_otherwise():
    params = _core.ControllerParams()
    params.continuous_tilt, params.tilt_control, params.tilt_duration = True, True, 1.5
    params.law_terms.integral_rate = 1.0
    control = _core.SwitchingController(params, _core.VehicleParams())
    state = _core.ControllerState()
    eta_d = np.array([0.01, 0.01, 0.01, 0.01, 0.01, 0.01])  # small: the servo stays where it is
    control.step(state, 0, np.zeros(6), np.zeros(6), eta_d, 0.0)
    assert state.alpha_target == 0.0
    # Resting at 0 deg: every DOF took this tick's error, z, roll and pitch (not reached at
    # 0 deg) too: Ki e dt with Ki = Kp.
    step = params.control_period * params.gains.kp * eta_d
    np.testing.assert_allclose(state.law.integral, step, rtol=1e-12)
    # Under way (measured 7 deg, target 0) with every error below 0.3 references (x at 0.1):
    # it integrates on.
    control.step(state, 1, np.zeros(6), np.zeros(6), eta_d, 7 * DEG)
    np.testing.assert_allclose(state.law.integral, 2 * step, rtol=1e-12)
    # Under way with x at 0.31 references: frozen.
    far = eta_d.copy()
    far[0] = 0.031
    control.step(state, 2, np.zeros(6), np.zeros(6), far, 7 * DEG)
    np.testing.assert_allclose(state.law.integral, 2 * step, rtol=1e-12)
    # At 0.29 references: on again.
    near = eta_d.copy()
    near[0] = 0.029
    control.step(state, 3, np.zeros(6), np.zeros(6), near, 7 * DEG)
    np.testing.assert_allclose(state.law.integral, 2 * step + params.control_period * params.gains.kp * near,
                               rtol=1e-12)
    # On the planner's slow servos (2.5 s and up) it stays frozen while the servo moves.
    params.tilt_duration = 2.5
    control = _core.SwitchingController(params, _core.VehicleParams())
    state = _core.ControllerState()
    control.step(state, 0, np.zeros(6), np.zeros(6), eta_d, 0.0)
    control.step(state, 1, np.zeros(6), np.zeros(6), eta_d, 7 * DEG)
    np.testing.assert_allclose(state.law.integral, step, rtol=1e-12)


def test_continuous_tilt_holds_the_paper_scenario_in_still_water():
    r = tturt.simulate(tturt.SCENARIOS["simulation"].eta0, tturt.SCENARIOS["simulation"].eta_d, tilt_duration=1.5,
                       preset="real-water-tilt-control", max_thrust=60.0)
    assert r.converged and not r.diverged
    # The servo as a slow actuator: many 15 deg steps, and time spent between the configurations.
    between = (r.alpha > 20 * DEG) & (r.alpha < 70 * DEG)
    assert r.switches > 10 and 0.05 < between.mean() < 0.95


# --- continuous tilt's servo planner (the predictive policy) --------------------------

def continuous_params(predictive, tilt_duration=4.0):
    params = _core.ControllerParams()
    params.continuous_tilt, params.tilt_control, params.tilt_duration = True, True, tilt_duration
    if predictive:
        params.policy = tturt.model.names.make_policy("predictive", {"rollout_step": 0.02, "period": 0.2})
    return params


def candidate_cost(params, eta0, eta_d, alpha, target):
    """The planner's cost of one candidate, rolled out here from the bound parts: the greedy
    continuous-tilt controller at rollout_step against the nominal plant, the servo at rest
    at alpha and sent to target, the summed 2-norm of the dimensionless error over
    ceil((T_tilt + horizon) / rollout_step) ticks."""
    inner = continuous_params(predictive=False, tilt_duration=params.tilt_duration)
    h = inner.control_period = params.policy.option("rollout_step")
    control = _core.SwitchingController(inner, _core.VehicleParams())
    plant_params = _core.PlantParams()
    plant_params.servo.tilt_duration = params.tilt_duration
    plant = _core.Plant(plant_params)
    s = _core.PlantState()
    s.eta, s.servo.alpha_start, s.servo.alpha_end = np.asarray(eta0, float), alpha, alpha
    state = _core.ControllerState()
    state.alpha_target = target
    cost = 0.0
    for tick in range(math.ceil((params.tilt_duration + params.policy.option("horizon")) / h - 1e-9)):
        out = control.step(state, tick, s.eta, s.nu, np.asarray(eta_d, float), plant.tilt_angle(s, tick * h))
        plant.command_tilt(s, out.alpha_command, tick * h)
        cost += np.linalg.norm(out.dimless)
        plant.step(s, out.thrust, tick * h, h)
    return cost


@pytest.mark.parametrize("case, at", [(1, 30), (8, 30), (11, 75)])
def test_the_servo_planner_steps_towards_the_candidate_whose_rollout_is_best(case, at):
    """While the servo rests, the planner rolls out one candidate per grid angle and steps one
    15 deg towards the cheapest when it is 5 % below the greedy rule's own (the candidate of the
    angle the servo rests at), as rolled out here independently. Cases where the greedy rule
    goes elsewhere: the decision is the planner's."""
    params = continuous_params(predictive=True)
    c = cases(12, 77, "level")[case]
    alpha = at * DEG
    costs = [candidate_cost(params, c["eta0"], c["eta_d"], alpha, k * 15 * DEG) for k in range(7)]
    best, here = int(np.argmin(costs)), at // 15
    assert costs[best] < 0.95 * costs[here]
    expected = (here + np.sign(best - here)) * 15 * DEG
    moves = {}
    for name, predictive in (("planner", True), ("greedy", False)):
        state = _core.ControllerState()
        state.alpha_target = alpha
        control = _core.SwitchingController(continuous_params(predictive), _core.VehicleParams())
        moves[name] = control.step(state, 0, np.asarray(c["eta0"], float), np.zeros(6), np.asarray(c["eta_d"], float),
                                   alpha).alpha_command
        assert state.evaluations == int(predictive)
    assert moves["planner"] == pytest.approx(expected, abs=1e-12)
    assert moves["greedy"] != pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize("case, at", [(9, 30), (3, 60), (0, 60)])
def test_the_servo_planner_leaves_the_move_to_the_greedy_rule_for_less_than_5_percent(case, at):
    """Where the best candidate is less than 5 % cheaper than the greedy rule's own, the
    greedy rule moves, not towards the best."""
    params = continuous_params(predictive=True)
    c = cases(12, 77, "level")[case]
    alpha = at * DEG
    costs = [candidate_cost(params, c["eta0"], c["eta_d"], alpha, k * 15 * DEG) for k in range(7)]
    best, here = int(np.argmin(costs)), at // 15
    assert best != here and 0.95 * costs[here] <= costs[best] < costs[here]
    towards_best = (here + np.sign(best - here)) * 15 * DEG
    moves = []
    for predictive in (True, False):
        state = _core.ControllerState()
        state.alpha_target = alpha
        control = _core.SwitchingController(continuous_params(predictive), _core.VehicleParams())
        moves.append(control.step(state, 0, np.asarray(c["eta0"], float), np.zeros(6), np.asarray(c["eta_d"], float),
                                  alpha).alpha_command)
    assert moves[0] == moves[1] and moves[0] != pytest.approx(towards_best, abs=1e-6)


def test_the_servo_planner_evaluates_every_period_while_the_servo_rests_near_the_set_point_too():
    control = _core.SwitchingController(continuous_params(predictive=True), _core.VehicleParams())
    state = _core.ControllerState()
    step = lambda tick, error, alpha=0.0: control.step(state, tick, np.zeros(6), np.zeros(6),  # noqa: E731
                                                       np.asarray(error, float), alpha)
    step(0, [0.01, 0, 0, 0, 0, 0])   # 0.1 references: planned all the same
    assert state.evaluations == 1
    step(1, [0.11, 0, 0, 0, 0, 0])   # the next evaluation is due a period (0.2 s) later
    assert state.evaluations == 1
    step(20, [0.01, 0, 0, 0, 0, 0])
    assert state.evaluations == 2
    state.alpha_target = 15 * DEG    # the servo under way (measured 7 deg): none
    step(40, [0.01, 0, 0, 0, 0, 0], 7 * DEG)
    assert state.evaluations == 2
    step(41, [0.01, 0, 0, 0, 0, 0], 15 * DEG)  # arrived: at once
    assert state.evaluations == 3


@pytest.mark.parametrize("tilt_duration, planned", [(2.4, False), (2.5, True)])
def test_the_servo_planner_runs_on_slow_servos_only(tilt_duration, planned):
    """On faster servos the greedy rule alone did better in real water (docs/real-water.md)."""
    control = _core.SwitchingController(continuous_params(True, tilt_duration), _core.VehicleParams())
    state = _core.ControllerState()
    control.step(state, 0, np.zeros(6), np.zeros(6), np.array([0.5, 0, 0.5, 0, 0, 0]), 0.0)
    assert state.evaluations == int(planned)


@pytest.mark.parametrize("continuous, message", [(True, "continuous tilt's servo planner has no two-branch rollouts"),
                                                  (False, "the switching policy is not predictive")])
def test_rollouts_say_why_there_are_none(continuous, message):
    params = continuous_params(predictive=continuous) if continuous else _core.ControllerParams()
    control = _core.SwitchingController(params, _core.VehicleParams())
    with pytest.raises(ValueError, match=f"rollouts: {message}"):
        control.rollouts(_core.ControllerState(), 0, np.zeros(6), np.zeros(6), np.zeros(6))


def test_a_servo_planner_too_large_for_one_tick_is_refused():
    with pytest.raises(ValueError, match=r"policy_options\.horizon: continuous tilt's servo planner would roll out "
                                         r"702100 ticks in one control tick .* at most 100000"):
        tturt.simulate(LEVEL, LEVEL, t_end=1.0, tilt_duration=3.0, continuous_tilt=True, switching_policy="predictive",
                       policy_options={"horizon": 1000.0})


@pytest.mark.slow
def test_the_servo_planner_converges_still_water_random_starts_at_long_tilts_where_the_greedy_rule_does_not():
    """docs/real-water.md: at 4 s tilts in still water the planner converges in 14-16 of 16
    random starts (each of seeds 41-43), the greedy rule in 5-8. Here 10 cases (measured 10
    against 4), with margins of 2 and 1 runs."""
    work = cases(10, 41, "level")
    rate = lambda **opts: sum(tturt.simulate(**c, tilt_duration=4.0, record_every=0, preset="real-water-tilt-control",
                                             **opts).converged for c in work)
    planned, greedy = rate(), rate(switching_policy="paper")
    assert planned >= 8 and planned >= greedy + 5, (planned, greedy)


def test_the_servo_planner_counts_its_rollout_steps():
    # Each evaluation rolls out the 7 grid angles over ceil((4 + 3) / 0.02) = 350 ticks.
    c = cases(1, 41, "level")[0]
    control = _core.SwitchingController(continuous_params(predictive=True), _core.VehicleParams())
    state = _core.ControllerState()
    for tick in (0, 20, 40):  # due every 0.2 s, the servo kept at rest at 0 deg
        state.alpha_target = 0.0
        control.step(state, tick, np.asarray(c["eta0"], float), np.zeros(6), np.asarray(c["eta_d"], float), 0.0)
    assert state.evaluations == 3 and state.rollout_ticks == 3 * 7 * 350
    r = tturt.simulate(**c, tilt_duration=4.0, preset="real-water-tilt-control", record_every=0)
    assert r.rollout_steps > 0 and r.rollout_steps % (7 * 350) == 0


@pytest.mark.lcm
@pytest.mark.parametrize("preset, duration, expected", [
    ("real-water-tilt-control", 1.5, ("\n  tilt_control: true\n", "\n    observer_bandwidth: 1\n")),
    # a preset file: the thrust-off preset on tilt-control hardware, unharmful through the tilts
    ("unharmful.yaml", 3.0, ("\n  tilt_control: true\n", "\n  tilt_allocation: unharmful\n")),
    # the same from the command line, over the thrust-off preset
    ("real-water --tilt-control --tilt-allocation unharmful", 3.0,
     ("\n  tilt_control: true\n", "\n  tilt_allocation: unharmful\n")),
])
def test_tturt_sil_runs_a_preset_in_realistic_water_as_simulate_does(tmp_path, preset, duration, expected):
    """The daemon runs the preset: a lockstep SIL of the paper's start with --preset and
    --water is the simulate run of the same arguments (noise off: the SIL's metrics are of
    the states heard)."""
    import json
    import subprocess
    import sys

    from lcm_helpers import unique_url

    if preset.endswith(".yaml"):
        text = (PRESETS_DIR / "real-water.yaml").read_text()
        preset = tmp_path / preset
        preset.write_text(text.replace("tilt_control: false", "tilt_control: true\ntilt_allocation: unharmful"))
    report = tmp_path / "r.json"
    argv = [sys.executable, "-m", "tturt.cli", "sil", "--lockstep", "--no-realtime", "--no-setpoint-rate-limit",
            "--duration", "20", "--preset", *str(preset).split(), "--water", "realistic", "--seed", "9",
            "--eta-noise", "0", "0", "--tilt-duration", str(duration), "--lcm-url", unique_url(), "--json",
            str(report), "--quiet"]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert done.returncode in (0, 3), done.stderr
    data = json.loads(report.read_text())
    config = data["controller_config"]  # tturt-controller's configuration, as it read it
    assert all(line in config for line in expected)
    assert data["switches"] >= 2  # it tilted: the allocation while the servo moves was used
    rerun = tturt.RunSpec(scenario=data["spec"]).run()
    assert abs(rerun.mean_error_norm - data["mean_error_norm"]) < 1e-9


def test_the_tilt_control_presets_gains_are_the_bandwidth_design_it_states():
    """Kp = M w^2, Kd = 2 zeta M w with w = 1 rad/s (positions), 2 rad/s (angles), zeta 0.9,
    and Table 1's sliding term: the numbers in the file follow from the vehicle."""
    gains = tturt.model.library.load_preset("real-water-tilt-control").gains
    mass = np.array(_core.VehicleParams().mass)
    w = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 2.0])
    np.testing.assert_allclose(gains.kp, mass * w**2, rtol=1e-4)
    np.testing.assert_allclose(gains.kd, 2 * 0.9 * mass * w, rtol=1e-4)
    table1 = _core.Gains()
    for name in ("p", "lambda_", "a"):
        np.testing.assert_array_equal(getattr(gains, name), getattr(table1, name))


# --- the unharmful allocation while tilting (tilt_allocation) -------------------------

@pytest.mark.slow
def test_thrusting_through_slow_tilts_unharmfully_keeps_the_predictive_policys_still_water():
    """docs/real-water.md point 6: least squares through a slow tilt kicks the half being
    left (the predictive policy with tilt control held 0-5 of 20 random starts at 4 s);
    the unharmful allocation never pushes a DOF against the law's demand."""
    work = cases(6, 20261221)
    unharmful = sum(tturt.simulate(**c, tilt_duration=4.0, preset="real-water", tilt_control=True,
                                   tilt_allocation="unharmful", record_every=0).converged for c in work)
    least_squares = sum(tturt.simulate(**c, tilt_duration=4.0, preset="real-water", tilt_control=True,
                                       record_every=0).converged for c in work)
    assert unharmful >= 5 and unharmful >= least_squares + 3, (unharmful, least_squares)


def test_the_tilt_allocation_changes_only_the_ticks_of_a_tilt():
    start = dict(eta0=tturt.SCENARIOS["simulation"].eta0, eta_d=tturt.SCENARIOS["simulation"].eta_d,
                 tilt_duration=1.5, tilt_control=True, t_end=4.0)
    ls, un = tturt.simulate(**start), tturt.simulate(**start, tilt_allocation="unharmful")
    first = np.flatnonzero(ls.tilting)[0]
    np.testing.assert_array_equal(un.thrust[:first], ls.thrust[:first])  # before the first tilt: the same
    assert un.tilting[first] and np.any(un.thrust[first:] != ls.thrust[first:])


@pytest.mark.parametrize("kwargs, match", [
    ({"tilt_allocation": "gentle", "tilt_control": True},
     r"unknown tilt_allocation 'gentle'; choose one of \['least-squares', 'unharmful'\]"),
    ({"tilt_allocation": "unharmful"}, "tilt_allocation: has no effect without tilt_control"),
])
def test_bad_tilt_allocations_are_refused_naming_the_argument(kwargs, match):
    with pytest.raises(ValueError, match=match):
        tturt.simulate(LEVEL, LEVEL, t_end=1.0, **kwargs)


def test_a_tilt_allocation_without_tilt_control_in_a_file_names_the_line(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("controller:\n  law: pdsmc\n  tilt_allocation: unharmful\n")
    with pytest.raises(ValueError, match=r"c.yaml:3: controller.tilt_allocation: has no effect without tilt_control"):
        tturt.simulate(LEVEL, LEVEL, t_end=1.0, scenario=str(path))
