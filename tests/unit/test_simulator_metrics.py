"""The core simulator's on-the-fly metrics and decimated record (SimulationParams
.record_every, .convergence_window, .allowable_dimless; SimulationLog.metrics), the
size refusal, and the benchmark's bare RK4 against the plant.

The reference for the metrics is the array computation tturt.SimulationResult made
from a full record (every tick), written out here once more."""
import dataclasses
import math
import time

import numpy as np
import pytest

import tturt
from tturt import _core

SIM = tturt.SCENARIOS["simulation"]
DT = 0.01  # ControllerParams' default control period


def core_args(eta0=SIM.eta0, eta_d=SIM.eta_d, *, law=_core.ControlLaw.PDSMC, tilt=0.6, t_end=60.0,
              body_wrench=None, eta_noise=0.0, seed=0, **sim_fields):
    """(plant, controller, eta0, eta_d, sim) for _core.simulate, built as tturt.simulate does."""
    params = _core.ControllerParams()
    params.law = law
    params.tilt_duration = tilt
    controller = _core.SwitchingController(params, _core.VehicleParams())
    plant = _core.PlantParams()
    plant.servo.tilt_duration = tilt
    if body_wrench is not None:
        plant.disturbance.body_wrench = np.asarray(body_wrench, dtype=float)
    sim = _core.SimulationParams()
    sim.t_end = t_end
    sim.noise.eta_std = np.full(6, eta_noise)
    sim.noise.seed = seed
    for name, value in sim_fields.items():
        setattr(sim, name, value)
    return plant, controller, np.asarray(eta0, dtype=float), np.asarray(eta_d, dtype=float), sim


def run(**kwargs):
    return _core.simulate(*core_args(**kwargs))


def array_metrics(log, window=10.0, allowable=1.0) -> dict:
    """What SimulationResult computes from a full record (simulation.py's properties)."""
    t, dimless = np.array(log.t), np.array(log.dimless)
    diverged = log.diverged_tick >= 0
    if diverged or len(t) == 0:
        converged, final, mean = False, math.inf, math.inf
    else:
        in_window = t >= t[-1] - window + 1e-12
        converged = bool(np.max(dimless[in_window]) < allowable)
        final = float(np.max(dimless[-1]))
        mean = float(np.mean(np.linalg.norm(dimless, axis=1)))
    return dict(converged=converged, final_max_dimless=final, mean_error_norm=mean, switches=int(log.switches),
                diverged_tick=int(log.diverged_tick))


def core_metrics(log) -> dict:
    """The metrics of a SimulationLog, or a SimulationMetrics itself, as a dict."""
    m = getattr(log, "metrics", log)
    return dict(converged=m.converged, final_max_dimless=m.final_max_dimless, mean_error_norm=m.mean_error_norm,
                switches=m.switches, diverged_tick=m.diverged_tick)


def assert_metrics_match(log, window=10.0, allowable=1.0):
    got, want = core_metrics(log), array_metrics(log, window, allowable)
    assert got["converged"] is want["converged"]
    assert got["switches"] == want["switches"] and got["diverged_tick"] == want["diverged_tick"]
    for key in ("final_max_dimless", "mean_error_norm"):
        if math.isinf(want[key]):
            assert got[key] == want[key]
        else:
            assert got[key] == pytest.approx(want[key], rel=1e-12, abs=0.0)
    return got


# --- metrics against the arrays ---------------------------------------------------

def test_metrics_of_a_converged_run_match_the_arrays():
    log = run()
    got = assert_metrics_match(log)
    assert got["converged"] and got["diverged_tick"] == -1 and got["switches"] > 0
    assert got["final_max_dimless"] == float(np.max(np.array(log.dimless)[-1]))  # a max: exact


def test_metrics_of_a_run_not_yet_converged_match_the_arrays():
    got = assert_metrics_match(run(t_end=5.0))
    assert not got["converged"] and got["diverged_tick"] == -1
    assert got["final_max_dimless"] >= 1.0


@pytest.mark.parametrize("kwargs", [
    dict(law=_core.ControlLaw.PD, tilt=1.5, t_end=30.0),
    dict(tilt=0.0, t_end=20.0),
    dict(t_end=20.0, eta_noise=0.002, seed=4),  # the record's dimless is the true state's, not the measured
    dict(t_end=20.0, body_wrench=[2.0, -1.0, 3.0, 0.2, -0.1, 0.3]),
])
def test_metrics_match_the_arrays_in_other_runs(kwargs):
    assert_metrics_match(run(**kwargs))


@pytest.mark.parametrize("window", [0.005, 0.5, 3.0, 10.0, 59.99, 100.0])
def test_the_convergence_window_is_the_arrays_one(window):
    assert_metrics_match(run(t_end=20.0, convergence_window=window), window=window)


def test_converged_is_a_strict_comparison_with_allowable_dimless():
    log = run(t_end=20.0)
    t, dimless = np.array(log.t), np.array(log.dimless)
    window_max = float(np.max(dimless[t >= t[-1] - 10.0 + 1e-12]))
    at = run(t_end=20.0, allowable_dimless=window_max)
    above = run(t_end=20.0, allowable_dimless=float(np.nextafter(window_max, math.inf)))
    assert not at.metrics.converged and above.metrics.converged
    assert_metrics_match(at, allowable=window_max)
    # The metrics options change nothing else.
    np.testing.assert_array_equal(np.array(at.eta), np.array(log.eta))


def test_metrics_of_a_diverged_run():
    # A pitch moment far beyond the thrusters' drives theta past 85 deg.
    log = run(t_end=20.0, body_wrench=[0, 0, 0, 0, 2000.0, 0])
    got = assert_metrics_match(log)
    assert got["diverged_tick"] > 0 and not got["converged"]
    assert math.isinf(got["final_max_dimless"]) and math.isinf(got["mean_error_norm"])
    k = got["diverged_tick"]
    eta = np.array(log.eta)
    assert np.all(np.isfinite(eta[:k])) and np.all(np.isnan(eta[k:]))


def test_metrics_pickle_and_do_not_hold_the_log():
    import gc
    import pickle
    import weakref

    log = run(t_end=5.0)
    metrics = log.metrics
    again = pickle.loads(pickle.dumps(metrics))
    assert core_metrics(again) == core_metrics(metrics) == core_metrics(log)
    alive = weakref.ref(log)
    del log
    gc.collect()
    assert alive() is None and metrics.switches == again.switches  # the metrics are a copy


def test_core_metrics_equal_the_simulation_result_properties():
    r = tturt.simulate(SIM.eta0, SIM.eta_d, controller="pdsmc", tilt_duration=0.6, t_end=60.0)
    log = _core.simulate(*core_args())
    np.testing.assert_array_equal(r.dimless, np.array(log.dimless))  # the same run
    m = log.metrics
    assert m.converged is r.converged and m.switches == r.switches
    assert m.final_max_dimless == pytest.approx(r.final_max_dimless, rel=1e-12, abs=0.0)
    assert m.mean_error_norm == pytest.approx(r.mean_error_norm, rel=1e-12, abs=0.0)


# --- record_every -------------------------------------------------------------------

FIELDS = ("t", "eta", "nu", "alpha", "thrust", "configuration", "tilting", "dimless")


@pytest.mark.parametrize("kwargs", [dict(t_end=20.0), dict(t_end=20.0, body_wrench=[0, 0, 0, 0, 2000.0, 0])],
                         ids=["converging", "diverged"])
@pytest.mark.parametrize("every", [2, 7, 1999, 2000, 5000])
def test_record_every_keeps_every_nth_row_and_the_metrics(kwargs, every):
    full = run(**kwargs)
    decimated = run(record_every=every, **kwargs)
    for name in FIELDS:
        np.testing.assert_array_equal(np.array(getattr(decimated, name)), np.array(getattr(full, name))[::every],
                                      err_msg=name)
    assert core_metrics(decimated) == core_metrics(full)  # every tick, recorded or not: exactly
    assert decimated.rk4_steps == full.rk4_steps and decimated.diverged_tick == full.diverged_tick


def test_record_every_after_a_divergence_fills_the_rows_not_simulated():
    every = 3
    log = run(t_end=20.0, body_wrench=[0, 0, 0, 0, 2000.0, 0], record_every=every)
    k = log.diverged_tick
    ticks = np.arange(len(np.array(log.t))) * every
    np.testing.assert_array_equal(np.array(log.t), ticks * DT)
    late = ticks >= k
    assert late.any() and (~late).any()
    for name in ("eta", "nu", "alpha", "thrust", "dimless"):
        values = np.array(getattr(log, name))
        assert np.all(np.isnan(values[late])) and np.all(np.isfinite(values[~late])), name
    assert not np.array(log.tilting)[late].any()


def test_record_every_zero_records_nothing_and_keeps_the_metrics():
    for kwargs in (dict(), dict(t_end=20.0, body_wrench=[0, 0, 0, 0, 2000.0, 0])):
        full = run(**kwargs)
        none = run(record_every=0, **kwargs)
        for name in FIELDS:
            array = np.array(getattr(none, name))
            assert array.shape[0] == 0 and array.shape[1:] == np.array(getattr(full, name)).shape[1:], name
        assert core_metrics(none) == core_metrics(full)
        assert none.rk4_steps == full.rk4_steps


def test_bad_metrics_options_are_refused_by_name():
    for name, value in (("record_every", -1), ("convergence_window", 0.0), ("convergence_window", math.inf),
                        ("allowable_dimless", 0.0), ("allowable_dimless", math.nan)):
        with pytest.raises(ValueError, match=name):
            run(t_end=1.0, **{name: value})


def test_a_record_too_large_is_refused_before_allocating():
    # 2e7 ticks of 194 bytes = 3.6 GiB > 2 GiB: refused at once, naming both knobs and the size.
    start = time.perf_counter()
    with pytest.raises(ValueError, match="record_every") as info:
        run(t_end=200_000.0)
    assert time.perf_counter() - start < 1.0
    message = str(info.value)
    assert "t_end" in message and "200000" in message and "MiB" in message and "2048 MiB" in message
    # What the message suggests is accepted: a sparser record (checked through the size
    # alone: running 2e8 RK4 steps is not this test's business).
    rows = 1 + (20_000_000 - 1) // 2
    assert _core.MAX_RECORD_BYTES == 2 * 2**30 and _core.RECORD_BYTES_PER_TICK == 194
    assert rows * _core.RECORD_BYTES_PER_TICK <= _core.MAX_RECORD_BYTES


# --- the bare RK4 of the benchmark ------------------------------------------------

def test_bare_rk4_is_the_plant_under_a_held_force():
    f = np.array([10.0, -5.0, 8.0, -3.0])
    tau = _core.thrust_matrix(0.0) @ f
    eta0 = np.asarray(SIM.eta0, dtype=float)
    nu0 = np.array([0.1, -0.05, 0.02, 0.03, -0.02, 0.05])
    plant = _core.Plant(_core.PlantParams())
    state = _core.PlantState()
    state.eta, state.nu = eta0, nu0
    steps = 1000
    plant.advance(state, f, 0, steps, 0.001)
    eta, nu = _core.bare_rk4(steps, eta0, nu0, tau, 0.001)
    np.testing.assert_allclose(eta, state.eta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(nu, state.nu, rtol=0, atol=1e-12)
    # Repeats start over from the same state.
    again = _core.bare_rk4(steps, eta0, nu0, tau, 0.001, 3)
    np.testing.assert_array_equal(again[0], eta)
    with pytest.raises(ValueError, match="steps"):
        _core.bare_rk4(-1)


def test_the_real_water_bare_rk4_is_the_plant_with_a_lag_a_current_and_a_cg_offset():
    """The benchmark's real-water limit integrates the same model as the plant: its ratio is honest."""
    params = _core.PlantParams()
    params.thrusters.time_constant = 0.15
    params.disturbance.current_ned = np.array([0.2, -0.1, 0.0])
    vehicle = params.vehicle
    vehicle.cg_offset = np.array([0.001, -0.0005, 0.01])
    params.vehicle = vehicle
    plant, state = _core.Plant(params), _core.PlantState()
    eta0 = np.asarray(SIM.eta0, dtype=float)
    nu0 = np.array([0.1, -0.05, 0.02, 0.03, -0.02, 0.05])
    state.eta, state.nu = eta0, nu0
    f = np.array([10.0, -5.0, 8.0, -3.0])
    plant.advance(state, f, 0, 1000, 0.001)
    terms = dict(eta0=eta0, nu0=nu0, thrust0=np.zeros(4), b=_core.thrust_matrix(0.0), f_cmd=f, time_constant=0.15,
                 current=params.disturbance.current_ned, cg_offset=vehicle.cg_offset,
                 weight=vehicle.dry_mass * vehicle.gravity)
    eta, nu, thrust = _core.bare_rk4_real(1000, noise_every=10, seed=3, **terms)
    for got, want in ((eta, state.eta), (nu, state.nu), (thrust, state.thrust)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert np.abs(thrust - f).max() < 0.01 * np.abs(f).max()  # the lag has settled after 1 s (0.15 s)
    without = dict(terms, current=np.zeros(3), cg_offset=np.zeros(3))  # each term matters
    assert np.abs(_core.bare_rk4_real(1000, **without)[0] - eta).max() > 1e-3
    with pytest.raises(ValueError, match="time_constant"):
        _core.bare_rk4_real(10, **dict(terms, time_constant=0.0))


@pytest.mark.parametrize("options", [
    dict(),
    dict(time_constant=0.05),
    dict(restrict=True),
    dict(current=[0.1, -0.05, 0.02], cg=[0.0, 0.01, 0.02]),
])
def test_advance_is_step_after_step(options):
    # Through a tilt with thrust (B at each stage time) and at rest, both ways, bit for bit.
    params = _core.PlantParams()
    params.thrusters.time_constant = options.get("time_constant", 0.0)
    params.restrict_xy_in_vertical = options.get("restrict", False)
    if "current" in options:
        params.disturbance.current_ned = np.asarray(options["current"])
        params.vehicle.cg_offset = np.asarray(options["cg"])
    plant = _core.Plant(params)
    f = np.array([10.0, -5.0, 8.0, -3.0])
    a, b = _core.PlantState(), _core.PlantState()
    for s in (a, b):
        s.eta = np.asarray(SIM.eta0, dtype=float)
    h, per_tick = 0.001, 10
    for tick in range(150):
        if tick in (20, 100):
            for s in (a, b):
                plant.command_tilt(s, math.pi / 2 if tick == 20 else 0.0, tick * per_tick * h)
        thrust = np.zeros(4) if 40 <= tick < 60 else f
        plant.advance(a, thrust, tick * per_tick, per_tick, h)
        for j in range(per_tick):
            plant.step(b, thrust, (tick * per_tick + j) * h, h)
        for name in ("eta", "nu", "thrust"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=f"{name} at tick {tick}")


# --- the same metrics from arrays (states recorded elsewhere) -----------------------

def test_run_metrics_of_a_full_record_are_the_runs_own():
    for kwargs in (dict(), dict(t_end=5.0), dict(t_end=20.0, body_wrench=[0, 0, 0, 0, 2000.0, 0])):
        log = run(**kwargs)
        again = _core.run_metrics(np.array(log.t), np.array(log.dimless), log.switches, log.diverged_tick)
        assert core_metrics(again) == core_metrics(log)


def test_run_metrics_of_irregular_ticks_match_the_arrays():
    # Like states heard over LCM: uneven times, a window that is not a whole number of ticks.
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.005, 0.02, 3000))
    dimless = np.abs(rng.normal(0.0, 1.0, (3000, 6))) * np.exp(-t / 5.0)[:, None]
    for window, allowable in ((10.0, 1.0), (2.5, 0.1), (1e3, 3.0)):
        got = _core.run_metrics(t, dimless, convergence_window=window, allowable_dimless=allowable)
        in_window = t >= t[-1] - window + 1e-12
        assert got.converged is bool(np.max(dimless[in_window]) < allowable)
        assert got.final_max_dimless == np.max(dimless[-1])
        assert got.mean_error_norm == pytest.approx(np.mean(np.linalg.norm(dimless, axis=1)), rel=1e-12, abs=0)


def test_run_metrics_edge_cases():
    empty = _core.run_metrics(np.zeros(0), np.zeros((0, 6)))
    assert not empty.converged and math.isinf(empty.final_max_dimless) and math.isinf(empty.mean_error_norm)
    t = np.arange(5) * 0.01
    dimless = np.full((5, 6), 0.5)
    dimless[2, 3] = np.nan  # NaN propagates as NumPy's max and mean would
    nan = _core.run_metrics(t, dimless)
    assert not nan.converged and nan.final_max_dimless == 0.5 and math.isnan(nan.mean_error_norm)
    dimless[2, 3] = np.inf
    inf = _core.run_metrics(t, dimless)
    assert not inf.converged and math.isinf(inf.mean_error_norm)
    with pytest.raises(ValueError, match="dimless"):
        _core.run_metrics(t, np.zeros((4, 6)))
    with pytest.raises(ValueError, match="convergence_window"):
        _core.run_metrics(t, dimless, convergence_window=-1.0)


# --- tturt.run.metrics: the one implementation simulate, the SIL and logs share ---------------

@pytest.mark.parametrize("kwargs", [dict(tilt_duration=0.6, t_end=30.0), dict(tilt_duration=1.5, t_end=30.0),
                                    dict(tilt_duration=0.6, t_end=5.0, eta_noise_std=0.01, seed=2),
                                    dict(tilt_duration=0.6, t_end=5.0, body_wrench=[0, 0, 0, 0, 3000.0, 0])])
def test_the_metrics_of_simulates_arrays_are_simulates(kwargs):
    """tturt.run.metrics.run_metrics of the rows simulate recorded gives the very numbers the
    core computed during the run (a diverged run included)."""
    from tturt.run import metrics

    result = tturt.simulate(SIM.eta0, SIM.eta_d, **kwargs)
    errors = metrics.tracking_errors(result.eta, SIM.eta_d)
    again = metrics.run_metrics(result.t, result.dimless, result.switches, result.diverged_at, errors)
    assert again == result.metrics()
    assert (result.metrics()["steady_offset"] is None) == result.diverged
    rebuilt = tturt.SimulationResult(t=result.t, eta=result.eta, nu=result.nu, alpha=result.alpha,
                                     thrust=result.thrust, configuration=result.configuration,
                                     tilting=result.tilting, dimless=result.dimless, switches=result.switches,
                                     diverged_at=result.diverged_at, rk4_steps=0, options={"eta_d": SIM.eta_d})
    assert rebuilt.metrics() == result.metrics()  # arrays recorded elsewhere: the same function
    # Without the set point only the errors' magnitudes are known: no steady offset.
    bare = dataclasses.replace(rebuilt, options={})
    assert bare.metrics()["steady_offset"] is None


def test_states_heard_over_lcm_give_simulates_metrics():
    """A lockstep SIL's states are stamped with the simulated time in us: state_metrics of
    them, from a set point at utime 0 for the run's duration, is simulate's."""
    from tturt.run import metrics

    result = tturt.simulate(SIM.eta0, SIM.eta_d, t_end=20.0)
    utimes = np.round(result.t * 1e6).astype(np.int64)
    got = metrics.state_metrics(utimes, result.eta, SIM.eta_d, start_utime=0, duration=20.0,
                                switches=result.switches)
    assert got.pop("states") == 2000
    assert got["converged"] == result.converged and got["switches"] == result.switches
    assert got["final_max_dimless"] == pytest.approx(result.final_max_dimless, rel=0, abs=1e-12)
    assert got["mean_error_norm"] == pytest.approx(result.mean_error_norm, rel=0, abs=1e-12)
    # States before the run's start and after its end are not the run.
    late = metrics.state_metrics(utimes + 5_000_000, result.eta, SIM.eta_d, start_utime=5_000_000, duration=10.0)
    early = metrics.run_metrics(result.t[:1000], result.dimless[:1000])
    assert late["states"] == 1000 and late["mean_error_norm"] == pytest.approx(early["mean_error_norm"], abs=1e-12)


def test_the_run_window_is_exact_to_the_microsecond():
    from tturt.run import metrics

    utimes = np.array([-1, 0, 1, 9_999_999, 10_000_000, 10_000_001])
    np.testing.assert_array_equal(metrics.run_window(utimes, 0, 10.0), [0, 1, 1, 1, 0, 0])
    np.testing.assert_array_equal(metrics.run_window(utimes, 0, end_utime=10_000_000), [0, 1, 1, 1, 1, 0])
    np.testing.assert_array_equal(metrics.run_window(utimes, 1, None), [0, 0, 1, 1, 1, 1])
    empty = metrics.run_metrics(np.zeros(0), np.zeros((0, 6)))
    assert not empty["converged"] and math.isinf(empty["final_max_dimless"])


def test_dimensionless_errors_of_many_rows_are_the_controllers_row_by_row():
    from tturt import _core
    from tturt.run import metrics

    rng = np.random.default_rng(11)
    eta = rng.uniform(-4.0, 4.0, (500, 6))  # angles beyond pi: wrapped
    eta_d = rng.uniform(-1.0, 1.0, 6)
    reference = _core.SwitchingController(_core.ControllerParams(), _core.VehicleParams())
    rows = [reference.dimensionless(_core.SwitchingController.error(e, eta_d)) for e in eta]
    assert np.array_equal(metrics.dimensionless_errors(eta, eta_d), np.array(rows))
    with pytest.raises(ValueError, match="eta_d: 3 rows for 500 poses"):
        _core.dimensionless_errors(eta, eta[:3], reference)


# --- the steady offset ----------------------------------------------------------------

def numpy_offset(result, eta_d, window=10.0):
    """|mean (eta_d - eta)| over t >= t_last - window, angles wrapped: from a full record."""
    e = np.asarray(eta_d, dtype=float) - result.eta[result.t >= result.t[-1] - window + 1e-12]
    e[:, 3:] = np.angle(np.exp(1j * e[:, 3:]))
    return np.abs(e.mean(axis=0))


@pytest.mark.parametrize("kwargs", [dict(), dict(water="realistic", seed=4, preset="real-water-tilt-control"),
                                    dict(eta_noise_std=0.02, seed=5, cg_offset=[0.002, 0.0, 0.01])])
def test_the_steady_offset_is_the_mean_error_of_the_last_ten_seconds(kwargs):
    """The core's steady_offset (every tick, the true state) against NumPy on a full
    record; recording nothing (record_every=0) changes nothing."""
    full = tturt.simulate(SIM.eta0, SIM.eta_d, t_end=25.0, record_every=1, **kwargs)
    offset = np.asarray(full.metrics()["steady_offset"])
    np.testing.assert_allclose(offset, numpy_offset(full, SIM.eta_d), rtol=1e-9, atol=1e-15)
    bare = tturt.simulate(SIM.eta0, SIM.eta_d, t_end=25.0, record_every=0, **kwargs)
    assert bare.metrics()["steady_offset"] == full.metrics()["steady_offset"]


def test_the_steady_offset_is_signed_mean_per_dof_of_the_window_only():
    """Errors held over the window give |e| per DOF; an error that swings about zero gives
    its mean, not its magnitude; ticks before the window do not count."""
    t = np.arange(0, 20, 0.01)
    errors = np.tile([0.02, -0.03, 0.0, 0.1, -0.05, 0.0], (len(t), 1))
    errors[:, 5] = np.where(np.arange(len(t)) % 2 == 0, 0.2, -0.2)  # swings: mean 0
    errors[t < 9.9, 0] = 5.0  # before the window
    dimless = np.abs(errors) / np.array([0.1] * 3 + [math.radians(10)] * 3)
    m = _core.run_metrics(t, dimless, errors=errors)
    np.testing.assert_allclose(m.steady_offset, [0.02, 0.03, 0.0, 0.1, 0.05, 0.0], rtol=1e-12, atol=1e-15)
    assert np.all(np.isnan(_core.run_metrics(t, dimless).steady_offset))  # magnitudes alone: none
    assert np.all(np.isnan(_core.run_metrics(t, dimless, diverged_tick=5, errors=errors).steady_offset))


def test_errors_of_the_wrong_length_are_refused_naming_them():
    t = np.arange(0, 1, 0.01)
    with pytest.raises(ValueError, match="errors: must have one row per tick"):
        _core.run_metrics(t, np.zeros((len(t), 6)), errors=np.zeros((3, 6)))


def test_the_steady_offset_survives_a_pickle():
    import pickle

    m = tturt.simulate(SIM.eta0, SIM.eta_d, t_end=12.0, record_every=0).core_metrics
    again = pickle.loads(pickle.dumps(m))
    assert np.array_equal(again.steady_offset, m.steady_offset) and np.all(np.isfinite(m.steady_offset))


def test_a_run_counts_its_rollouts_steps():
    """rollout_steps: the RK4 steps of the predictive policy's rollouts, one per rollout tick
    of each branch (the benchmark counts them with the plant's); none for another policy."""
    from tturt.viewer.recording import predictive_evaluations

    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=1.5, t_end=30.0, switching_policy="predictive")
    evaluations = predictive_evaluations(r)
    assert len(evaluations) >= 2
    # each re-rolled path holds its start and one pose per rollout tick
    assert r.rollout_steps == sum(len(e["switch_now"]) - 1 + len(e["stay"]) - 1 for e in evaluations)
    assert tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=1.5, t_end=30.0).rollout_steps == 0


@pytest.mark.parametrize("lag", [0.0, 0.15])
def test_a_current_given_to_a_plant_without_one_is_the_current_it_meets(lag):
    """AdvanceInCurrent on a plant built in still water: the current given counts (the model
    had been chosen by the plant's own, zero, current and ignored it)."""
    current = np.array([0.2, -0.1, 0.0])
    still, wet = _core.PlantParams(), _core.PlantParams()
    for p in (still, wet):
        p.thrusters.time_constant = lag
    wet.disturbance.current_ned = current
    f = np.array([10.0, -5.0, 8.0, -3.0])
    states = []
    for params in (still, wet):
        state = _core.PlantState()
        state.eta = np.asarray(SIM.eta0, dtype=float)
        _core.Plant(params).advance_in_current(state, f, 0, 100, 0.001, current)
        states.append(state)
    np.testing.assert_array_equal(states[0].eta, states[1].eta)
    np.testing.assert_array_equal(states[0].nu, states[1].nu)
