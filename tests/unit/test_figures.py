"""The figures (tturt.studies.plots) and the sweep's trajectory file keys (tturt.studies.sweep): what each
axis says it shows, that it shows it, and that nothing computed is lost or overwritten."""
from __future__ import annotations

import dataclasses
import io

import numpy as np
import pytest

import tturt
from tturt.studies import plots
from tturt.studies.sweep import duration_tag, milliseconds, run_key, sweep, trajectory_arrays

SIM = tturt.SCENARIOS["simulation"]
EXP = tturt.SCENARIOS["experiment"]


def render(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=40)
    return buffer.getvalue()


def axis_by_ylabel(fig, text: str):
    matching = [ax for ax in fig.axes if ax.get_ylabel() == text]
    assert len(matching) == 1, (text, [ax.get_ylabel() for ax in fig.axes])
    return matching[0]


@pytest.fixture(scope="module")
def close_durations():
    """Two tilting durations 0.4 ms apart: distinct cases whose names must not collide."""
    return sweep("simulation", controllers=["pd"], tilt_durations=[0.3, 0.3004], t_end=12.0, workers=2)


# --- names and keys -----------------------------------------------------------------------

def test_duration_tags_tell_distinct_durations_apart():
    assert [milliseconds(d) for d in (0.3, 1.5, 0.3004, 3.500125, 0.0, 0.1 + 0.2)] == \
        ["300", "1500", "300.4", "3500.125", "0", "300"]
    assert duration_tag(0.9) == "900ms" and duration_tag(0.9005) == "900.5ms"


def test_close_durations_keep_both_trajectories(close_durations):
    assert [r.case.tilt_duration for r in close_durations] == [0.3, 0.3004]
    arrays = trajectory_arrays(close_durations)
    assert {run_key(r.case) for r in close_durations} == {"pd_300ms", "pd_300.4ms"}
    assert len(arrays) == 2 * 8
    for r in close_durations:
        np.testing.assert_array_equal(arrays[f"{run_key(r.case)}/eta"], r.result.eta)
    # The runs really differ, so a collision would have lost one.
    assert not np.array_equal(arrays["pd_300ms/eta"], arrays["pd_300.4ms/eta"])
    with pytest.raises(ValueError, match="share the key 'pd_300ms'"):
        trajectory_arrays([close_durations[0], close_durations[0]])


def test_close_durations_get_a_figure_each(close_durations):
    figures = plots.sweep_figures(close_durations, "simulation")
    assert set(figures) == {"fig5_phase_pd.png", "fig9_error_norm.png", "timeseries_300ms.png",
                            "timeseries_300.4ms.png"}
    titles = [sub.get_suptitle() for sub in figures["fig5_phase_pd.png"].subfigs if sub.get_visible()]
    assert [t.split(":")[0] for t in titles] == ["300 ms", "300.4 ms"]
    assert figures["timeseries_300.4ms.png"].get_suptitle().startswith("Tilting duration 300.4 ms")


# --- Fig 5 --------------------------------------------------------------------------------

def test_phase_plot_small_multiples_say_what_they_plot():
    runs = {d: tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=d, t_end=60.0) for d in (0.3, 1.5)}
    fig = plots.phase_plot(runs, "PD-SMC")
    blocks = [sub for sub in fig.subfigs if sub.get_visible()]
    assert len(blocks) == 2  # one pair of panels per tilting duration
    labels = [(ax.get_xlabel(), ax.get_ylabel()) for sub in blocks for ax in sub.axes]
    assert labels == [("|e_x| / ref_x", "|e_z| / ref_z"), ("|e_yaw| / ref_yaw", "|e_pitch| / ref_pitch")] * 2
    assert "converged" in blocks[0].get_suptitle() and "not converged" in blocks[1].get_suptitle()
    # Each panel is scaled to its own run: the converged one is not squashed by the limit cycle.
    converged, cycling = blocks[0].axes[1], blocks[1].axes[1]
    assert converged.get_xlim()[1] < 0.8 * cycling.get_ylim()[1]
    for sub, r in zip(blocks, runs.values()):
        for ax, (i, j) in zip(sub.axes, ((0, 2), (5, 4))):
            assert ax.get_xlim()[1] >= np.max(r.dimless[:, i]) and ax.get_ylim()[1] >= np.max(r.dimless[:, j])
    assert render(fig)[:4] == b"\x89PNG"


# --- Figs 6-8 -----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def experiment_runs():
    """The experiment scenario: y, roll and yaw never move (1e-15-sized numerical noise at most)."""
    return {name: tturt.simulate(EXP.eta0, EXP.eta_d, controller=law, tilt_duration=0.3, t_end=20.0, **EXP.options)
            for name, law in (("PD", "pd"), ("PD-SMC", "pdsmc"))}


def test_time_series_never_autoscale_numerical_noise(experiment_runs):
    assert max(np.max(np.abs(r.eta[:, [1, 3, 5]])) for r in experiment_runs.values()) < 1e-6
    fig = plots.time_series_plot(experiment_runs, "experiment", EXP.eta_d)
    half = plots.MIN_HALF_SPAN_REFS
    for index, reference in ((1, 0.1), (3, 10.0), (5, 10.0)):
        ax = axis_by_ylabel(fig, plots.COORDINATES[index])
        lo, hi = ax.get_ylim()
        centre = EXP.eta_d[index] * (1.0 if index < 3 else 180.0 / np.pi)
        assert lo <= centre - half * reference and hi >= centre + half * reference, (index, lo, hi)
    assert render(fig)[:4] == b"\x89PNG"


def test_time_series_shade_the_allowable_band_and_show_configuration_and_thrust(experiment_runs):
    fig = plots.time_series_plot(experiment_runs, "experiment", EXP.eta_d)
    for index, name in enumerate(plots.COORDINATES):
        ax = axis_by_ylabel(fig, name)
        scale = 1.0 if index < 3 else 180.0 / np.pi
        reference = (0.1 if index < 3 else np.radians(10.0)) * scale
        bands = [p for p in ax.patches if np.isclose(p.get_height(), 2 * reference, rtol=1e-9)]
        assert len(bands) == 1, name
        assert bands[0].get_y() == pytest.approx(EXP.eta_d[index] * scale - reference)
        lo, hi = ax.get_ylim()
        for r in experiment_runs.values():  # the data fit
            assert lo <= np.min(r.eta[:, index] * scale) and np.max(r.eta[:, index] * scale) <= hi
    strip = axis_by_ylabel(fig, "configuration")
    assert [t.get_text() for t in strip.texts] == ["PD", "PD-SMC"]
    assert len(strip.collections) == 2 * 2  # per run: vertical spans and tilting spans
    thrust = axis_by_ylabel(fig, "largest thrust\nmax_i |f_i| [N]")
    assert thrust.get_yscale() == "log"
    for line, r in zip(thrust.lines, experiment_runs.values()):
        largest = np.max(np.abs(r.thrust), axis=1)
        drawn = np.asarray(line.get_ydata())
        np.testing.assert_array_equal(drawn[~r.tilting], largest[~r.tilting])
        assert np.all(np.isnan(drawn[r.tilting])) and r.tilting.any()  # thrust off: a gap


def test_time_series_without_a_set_point_still_have_a_minimum_span(experiment_runs):
    fig = plots.time_series_plot(experiment_runs, "no set point")
    lo, hi = axis_by_ylabel(fig, "y [m]").get_ylim()
    assert hi - lo >= 2 * plots.MIN_HALF_SPAN_REFS * 0.1
    render(fig)


# --- tturt simulate's figure --------------------------------------------------------------

def test_run_plot_holds_one_quantity_per_axis():
    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.6, t_end=20.0, max_thrust=30.0)
    fig = plots.run_plot(r, "one run", SIM.eta_d)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert sorted(labels) == sorted(list(plots.COORDINATES) + [
        "thrust f_i [N]", "tilt angle alpha [deg]", "|e_i| / ref_i", "||(|e_i| / ref_i)_i||_2"])
    alpha = axis_by_ylabel(fig, "tilt angle alpha [deg]")
    [line] = alpha.lines  # the tilt angle alone: no second quantity on its axis
    np.testing.assert_allclose(line.get_ydata(), np.degrees(r.alpha))
    norm = axis_by_ylabel(fig, "||(|e_i| / ref_i)_i||_2")
    np.testing.assert_allclose(norm.lines[0].get_ydata(), r.error_norm)
    thrust = axis_by_ylabel(fig, "thrust f_i [N]")
    assert [ln.get_ydata()[0] for ln in thrust.lines[4:]] == [30.0, -30.0]  # the run's thrust limit
    errors = axis_by_ylabel(fig, "|e_i| / ref_i")
    assert errors.get_yscale() == "log" and len(errors.lines) == 6
    assert render(fig)[:4] == b"\x89PNG"


@pytest.mark.slow
def test_run_plot_of_a_run_without_a_spec():
    """tturt log plot: a run read back from an LCM log has no spec; the defaults apply."""
    r = dataclasses.replace(tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.3, t_end=3.0), spec=None)
    fig = plots.run_plot(r, "a log", SIM.eta_d)
    assert len(axis_by_ylabel(fig, "thrust f_i [N]").lines) == 4  # no limit known: none drawn
    render(fig)
