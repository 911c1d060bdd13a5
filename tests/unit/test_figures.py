"""The figures (tturt.studies.plots) and the sweep's trajectory file keys (tturt.studies.sweep): what each
panel's model says it shows, that it shows it, that the drawing renders the model, and that nothing computed
is lost or overwritten."""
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


# --- the drawing of a panel ---------------------------------------------------------------

def test_draw_renders_what_the_panel_says():
    """The one test that reads matplotlib: every other test checks the models."""
    from matplotlib.figure import Figure

    x = np.linspace(0.0, 2.0, 5)
    panel = plots.Panel("y [m]", "t [s]", lines=(plots.Line(x, x ** 2, "a"), plots.Line(x[:1], x[:1], marker="o",
                                                                                        style="")),
                        rules=(plots.Rule(0.5, "set point"),), band=(0.25, 0.75), spans=(plots.Spans(((0.5, 1.0),),
                                                                                                        "0.9", label="tilt"),),
                        ylim=(-1.0, 5.0), yscale="linear", legend={"fontsize": 7})
    ax = Figure().subplots()
    plots.draw(ax, panel)
    assert (ax.get_ylabel(), ax.get_xlabel(), ax.get_ylim()) == ("y [m]", "t [s]", (-1.0, 5.0))
    assert len(ax.lines) == 3  # the rule and both series
    np.testing.assert_array_equal(ax.lines[1].get_ydata(), x ** 2)
    assert ax.lines[2].get_marker() == "o" and ax.lines[2].get_linestyle() == "None"
    band, span = ax.patches
    assert (band.get_y(), band.get_height()) == pytest.approx((0.25, 0.5))
    assert (span.get_x(), span.get_width()) == pytest.approx((0.5, 0.5))
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["set point", "a", "tilt"]
    log = plots.Panel("n", yscale="log", plain_log=True, lines=(plots.Line(x + 1, x + 1),))
    ax = Figure().subplots()
    plots.draw(ax, log)
    assert ax.get_yscale() == "log" and ax.yaxis.get_major_formatter()(20.0, 0) == "20"


def test_intervals_hold_the_masked_samples():
    t = np.arange(10) * 0.1
    mask = np.array([0, 1, 1, 0, 0, 1, 0, 0, 1, 1], dtype=bool)
    np.testing.assert_allclose(plots.intervals(t, mask), [(0.1, 0.3), (0.5, 0.6), (0.8, 1.0)])
    assert plots.intervals(t, np.zeros(10, dtype=bool)) == () and plots.intervals([], []) == ()


# --- Fig 5 --------------------------------------------------------------------------------

def test_phase_plot_small_multiples_say_what_they_plot():
    runs = {d: tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=d, t_end=60.0) for d in (0.3, 1.5)}
    model = plots.phase_model(runs, "PD-SMC")
    assert len(model.blocks) == 2  # one pair of panels per tilting duration
    labels = [(p.xlabel, p.ylabel) for block in model.blocks for p in block.panels]
    assert labels == [("|e_x| / ref_x", "|e_z| / ref_z"), ("|e_yaw| / ref_yaw", "|e_pitch| / ref_pitch")] * 2
    assert "converged" in model.blocks[0].title and "not converged" in model.blocks[1].title
    # Each panel is scaled to its own run: the converged one is not squashed by the limit cycle.
    converged, cycling = model.blocks[0].panels[1], model.blocks[1].panels[1]
    assert converged.xlim[1] < 0.8 * cycling.ylim[1]
    for block, r in zip(model.blocks, runs.values()):
        late = r.t >= r.t[-1] - plots.CONVERGENCE_WINDOW - 1e-9
        for panel, (i, j) in zip(block.panels, plots.PHASE_PAIRS):
            assert panel.xlim[1] >= np.max(r.dimless[:, i]) and panel.ylim[1] >= np.max(r.dimless[:, j])
            run, window, start, end = panel.lines
            # every sample drawn once: the run before the window, the window in red
            np.testing.assert_array_equal(np.concatenate([run.x, window.x]), r.dimless[:, i])
            assert len(window.x) == late.sum() and window.colour == "tab:red"
            assert (start.x[0], end.y[0]) == (r.dimless[0, i], r.dimless[-1, j])
            assert panel.disc == plots.ALLOWABLE_DIMLESS
    assert render(plots.phase_plot(runs, "PD-SMC"))[:4] == b"\x89PNG"


# --- Fig 9 --------------------------------------------------------------------------------

def test_error_norm_draws_diverged_runs_at_a_ceiling_and_crosses_the_unconverged():
    def record(duration, norm, converged, policy="paper"):
        return {"controller": "pdsmc", "switching_policy": policy, "tilt_duration": duration,
                "mean_error_norm": norm, "converged": converged}

    records = [record(0.3, 0.2, True), record(1.5, 4.0, False), record(0.3, 0.3, True, "predictive"),
               record(1.5, float("inf"), False, "predictive")]
    panel = plots.error_norm_model(records, "t").panels[plots.MEAN_NORM_LABEL]
    paper, predictive, crosses = panel.lines
    assert (paper.label, predictive.label, crosses.label) == ("PD-SMC", "PD-SMC + predictive", "not converged")
    np.testing.assert_array_equal(paper.x, [300.0, 1500.0])
    assert predictive.y[1] == pytest.approx(1.5 * 4.0) == panel.rules[0].y  # diverged: at the ceiling
    np.testing.assert_allclose(crosses.x, [1500.0, 1500.0])
    assert panel.yscale == "log" and panel.plain_log  # 0.2 to 6: a wide range
    calm = plots.error_norm_model(records[:1] + records[2:3], "t").panels[plots.MEAN_NORM_LABEL]
    assert calm.yscale == "linear" and calm.ylim == (0, None) and not calm.rules and len(calm.lines[-1].x) == 0
    assert render(plots.error_norm_plot(records, "t"))[:4] == b"\x89PNG"


# --- Figs 6-8 -----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def experiment_runs():
    """The experiment scenario: y, roll and yaw never move (1e-15-sized numerical noise at most)."""
    return {name: tturt.simulate(EXP.eta0, EXP.eta_d, controller=law, tilt_duration=0.3, t_end=20.0, **EXP.options)
            for name, law in (("PD", "pd"), ("PD-SMC", "pdsmc"))}


def test_time_series_never_autoscale_numerical_noise(experiment_runs):
    assert max(np.max(np.abs(r.eta[:, [1, 3, 5]])) for r in experiment_runs.values()) < 1e-6
    model = plots.time_series_model(experiment_runs, "experiment", EXP.eta_d)
    half = plots.MIN_HALF_SPAN_REFS
    for index, reference in ((1, 0.1), (3, 10.0), (5, 10.0)):
        lo, hi = model.panels[plots.COORDINATES[index]].ylim
        centre = EXP.eta_d[index] * (1.0 if index < 3 else 180.0 / np.pi)
        assert lo <= centre - half * reference and hi >= centre + half * reference, (index, lo, hi)
    assert render(plots.time_series_plot(experiment_runs, "experiment", EXP.eta_d))[:4] == b"\x89PNG"


def test_time_series_shade_the_allowable_band_and_show_configuration_and_thrust(experiment_runs):
    model = plots.time_series_model(experiment_runs, "experiment", EXP.eta_d)
    for index, name in enumerate(plots.COORDINATES):
        panel = model.panels[name]
        scale = 1.0 if index < 3 else 180.0 / np.pi
        reference = (0.1 if index < 3 else np.radians(10.0)) * scale
        centre = EXP.eta_d[index] * scale
        assert panel.band == pytest.approx((centre - reference, centre + reference))
        assert [rule.y for rule in panel.rules] == [pytest.approx(centre)]  # the set point
        lo, hi = panel.ylim
        for line, r in zip(panel.lines, experiment_runs.values()):  # each run, and the data fit
            np.testing.assert_array_equal(line.y, r.eta[:, index] * scale)
            assert lo <= np.min(line.y) and np.max(line.y) <= hi
    rows = model.strip.rows
    assert [row.name for row in rows] == ["PD", "PD-SMC"]
    for row, r in zip(rows, experiment_runs.values()):
        dt = r.t[1] - r.t[0]
        vertical = (r.configuration == 1) & ~r.tilting
        assert sum(b - a for a, b in row.vertical) == pytest.approx(vertical.sum() * dt)
        assert sum(b - a for a, b in row.tilting) == pytest.approx(r.tilting.sum() * dt) and r.tilting.any()
    thrust = model.panels[plots.LARGEST_THRUST_LABEL]
    assert thrust.yscale == "log"
    for line, r in zip(thrust.lines, experiment_runs.values()):
        largest = np.max(np.abs(r.thrust), axis=1)
        np.testing.assert_array_equal(line.y[~r.tilting], largest[~r.tilting])
        assert np.all(np.isnan(line.y[r.tilting]))  # thrust off: a gap


def test_time_series_without_a_set_point_still_have_a_minimum_span(experiment_runs):
    model = plots.time_series_model(experiment_runs, "no set point")
    panel = model.panels["y [m]"]
    assert panel.band is None and panel.rules == ()
    lo, hi = panel.ylim
    assert hi - lo >= 2 * plots.MIN_HALF_SPAN_REFS * 0.1


def test_a_diverged_run_flies_nothing_after_its_divergence():
    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.3, t_end=8.0)
    cut = dataclasses.replace(r, diverged_at=2.0)
    row = plots.strip_row("PD-SMC", cut, "C0")
    assert row.diverged_at == 2.0
    assert all(b <= 2.0 + 1e-9 for _, b in row.vertical + row.tilting)
    assert plots.strip_row("PD-SMC", r, "C0").tilting[-1][1] > 2.0  # the whole run has tilts after it


# --- tturt simulate's figure --------------------------------------------------------------

def test_run_plot_holds_one_quantity_per_panel():
    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.6, t_end=20.0, max_thrust=30.0)
    model = plots.run_model(r, "one run", SIM.eta_d)
    assert list(model.panels) == list(plots.COORDINATES) + [
        plots.THRUST_LABEL, plots.ALPHA_LABEL, plots.DIMLESS_LABEL, plots.NORM_LABEL]
    assert set(model.panels) == set(plots.RUN_LAYOUT)
    [line] = model.panels[plots.ALPHA_LABEL].lines  # the tilt angle alone: no second quantity on its panel
    np.testing.assert_allclose(line.y, np.degrees(r.alpha))
    norm = model.panels[plots.NORM_LABEL]
    np.testing.assert_allclose(norm.lines[0].y, r.error_norm)
    assert norm.rules[0].y == pytest.approx(np.mean(r.error_norm))
    assert norm.spans[0].intervals[0] == pytest.approx((r.t[-1] - plots.CONVERGENCE_WINDOW, r.t[-1]))
    thrust = model.panels[plots.THRUST_LABEL]
    assert [rule.y for rule in thrust.rules] == [30.0, -30.0]  # the run's thrust limit
    assert [ln.label for ln in thrust.lines] == ["f1", "f2", "f3", "f4"]
    assert thrust.spans[0].intervals == plots.intervals(r.t, r.tilting) != ()
    errors = model.panels[plots.DIMLESS_LABEL]
    assert errors.yscale == "log" and len(errors.lines) == 6
    assert min(ln.y.min() for ln in errors.lines) >= plots.DIMLESS_FLOOR
    assert render(plots.run_plot(r, "one run", SIM.eta_d))[:4] == b"\x89PNG"


@pytest.mark.slow
def test_run_plot_of_a_run_without_a_spec():
    """tturt log plot: a run read back from an LCM log has no spec; the defaults apply."""
    r = dataclasses.replace(tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.3, t_end=3.0), spec=None)
    model = plots.run_model(r, "a log", SIM.eta_d)
    assert model.panels[plots.THRUST_LABEL].rules == ()  # no limit known: none drawn
    assert render(plots.run_plot(r, "a log", SIM.eta_d))[:4] == b"\x89PNG"
