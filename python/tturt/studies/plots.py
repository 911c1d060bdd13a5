"""Figures in the style of the paper's Figs 5-9. Each function returns a matplotlib
Figure; saving it is the caller's business (the CLI). Figures are made without pyplot,
so they need no display and leave the user's backend alone.

Conventions of every figure here: one quantity per axis, labelled with its unit; the
dimensionless errors are written as what they are, |e_i| / ref_i (ref = 0.1 m for
positions, 10 deg for angles: the controller's references); the allowable region
(|e_i| < ref_i, i.e. |e_i| / ref_i < 1) is shaded; and an axis never spans less than
its allowable band, so numerical noise (1e-15 m in a DOF that does not move) is drawn
as the flat line it is instead of being autoscaled into apparent motion."""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..model.names import LAW_DISPLAY
from ..run.simulation import ALLOWABLE_DIMLESS, CONVERGENCE_WINDOW, SimulationResult

LABELS = LAW_DISPLAY
COORDINATES = ("x [m]", "y [m]", "z [m]", "roll [deg]", "pitch [deg]", "yaw [deg]")
NAMES = ("x", "y", "z", "roll", "pitch", "yaw")
#: The shaded allowable region, and the colours of the configurations.
ALLOWABLE_COLOUR = "0.88"
TILTING_COLOUR = "0.6"
VERTICAL_COLOUR = "tab:blue"
#: An axis of a coordinate spans at least this many references either side of its set point.
MIN_HALF_SPAN_REFS = 1.5


def duration_label(seconds: float) -> str:
    """'300 ms', '300.4 ms': whole milliseconds without decimals, else to the microsecond
    (the sweep's resolution), so two distinct durations never share a label."""
    from .sweep import milliseconds

    return f"{milliseconds(seconds)} ms"


def _settings(result: SimulationResult):
    """(references (6,) in m and rad, per-thruster thrust limit N, convergence window s) of
    a run: its scenario's, or the defaults (a run read back from a log has no spec)."""
    from .._ext import _core

    params = _core.ControllerParams()
    position, angle, max_thrust = params.position_reference, params.angle_reference, params.max_thrust
    window = CONVERGENCE_WINDOW
    spec = getattr(result, "spec", None)
    if spec is not None:
        try:
            scenario = spec.scenario_of()
        except Exception:  # a figure never fails for want of its settings
            scenario = None
        if scenario is not None:
            c = scenario.controller
            position, angle, max_thrust = c.position_reference, c.angle_reference, c.max_thrust
            window = scenario.simulation.convergence_window
    return np.array([position] * 3 + [angle] * 3), float(max_thrust), float(window)


def _scale(index: int) -> float:
    return 1.0 if index < 3 else 180.0 / np.pi


def _ref_text(references) -> str:
    return f"ref = {references[0]:g} m (x, y, z), {np.degrees(references[3]):g} deg (roll, pitch, yaw)"


def _coordinate_axis(ax, index: int, series, eta_d, reference: float) -> None:
    """Draws nothing itself: shades the allowable band eta_d +- ref, draws the set point,
    and sets limits spanning the data and at least MIN_HALF_SPAN_REFS refs around the
    set point (or around the data's middle without one)."""
    scale = _scale(index)
    values = np.concatenate([np.asarray(s, dtype=float)[np.isfinite(s)] for s in series] + [np.zeros(0)])
    lo, hi = (float(values.min()), float(values.max())) if values.size else (0.0, 0.0)
    if eta_d is not None:
        centre = eta_d[index] * scale
        ax.axhspan(centre - reference * scale, centre + reference * scale, color=ALLOWABLE_COLOUR, lw=0, zorder=0)
        ax.axhline(centre, color="k", ls="--", lw=0.7, zorder=1)
    else:
        centre = 0.5 * (lo + hi)
    half = MIN_HALF_SPAN_REFS * reference * scale
    lo, hi = min(lo, centre - half), max(hi, centre + half)
    pad = 0.05 * (hi - lo)
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_ylabel(COORDINATES[index])
    ax.grid(alpha=0.3)


def _window_start(result: SimulationResult, window: float) -> float:
    return float(result.t[-1]) - window if len(result.t) else 0.0


# --- Fig 5: phase plots -----------------------------------------------------------------

def phase_plot(results: Mapping[float, SimulationResult], title: str):
    """Fig 5 style, as small multiples: per tilting duration, |e_x|/ref_x against
    |e_z|/ref_z and |e_yaw|/ref_yaw against |e_pitch|/ref_pitch (the horizontal mode's DOF
    against the vertical mode's), each panel on its own scale so that converged runs and
    limit cycles are both legible; the last CONVERGENCE_WINDOW seconds (what decides
    convergence) in a second colour, the allowable region |e_i|/ref_i < 1 shaded."""
    items = sorted(results.items())
    n = max(1, len(items))
    columns = min(n, 3)
    rows = -(-n // columns)
    fig = Figure(figsize=(5.2 * columns, 2.65 * rows + 1.0), layout="constrained")
    blocks = np.atleast_1d(fig.subfigures(rows, columns, squeeze=False).ravel())
    pairs = ((0, 2), (5, 4))
    references, window = None, CONVERGENCE_WINDOW
    for block, (duration, result) in zip(blocks, items):
        references, _, window = _settings(result)
        d = result.dimless
        late = result.t >= _window_start(result, window) - 1e-9
        finite = d[np.all(np.isfinite(d), axis=1)]
        axes = block.subplots(1, 2)
        for ax, (i, j) in zip(axes, pairs):
            limit = 1.08 * max(3.0, float(np.max(finite[:, [i, j]])) if len(finite) else 3.0)
            theta = np.linspace(0.0, np.pi / 2, 100)
            ax.fill_between(ALLOWABLE_DIMLESS * np.cos(theta), ALLOWABLE_DIMLESS * np.sin(theta),
                            color=ALLOWABLE_COLOUR, lw=0, zorder=0)
            ax.plot(d[~late, i], d[~late, j], lw=0.7, color="tab:blue")
            ax.plot(d[late, i], d[late, j], lw=1.3, color="tab:red")
            ax.plot(d[0, i], d[0, j], "ko", ms=3.5)
            if len(finite):
                ax.plot(finite[-1, i], finite[-1, j], "s", ms=4, mfc="none", mec="tab:red", mew=1.2)
            ax.set_xlim(-0.03 * limit, limit)  # a DOF that stays at 0 is drawn off the spine, visibly
            ax.set_ylim(-0.03 * limit, limit)
            ax.set_aspect("equal")
            ax.set_xlabel(f"|e_{NAMES[i]}| / ref_{NAMES[i]}", fontsize=8)
            ax.set_ylabel(f"|e_{NAMES[j]}| / ref_{NAMES[j]}", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
        if result.diverged:
            status, colour = f"diverged at {result.diverged_at:g} s", "tab:red"
        elif result.converged:
            status, colour = "converged", "black"
        else:
            status, colour = f"not converged (final max {result.final_max_dimless:.2g})", "tab:red"
        block.suptitle(f"{duration_label(duration)}: {status}, {result.switches} switches", fontsize=9.5,
                       color=colour)
    for block in blocks[len(items):]:
        block.set_visible(False)
    handles = [Patch(color=ALLOWABLE_COLOUR, label=f"allowable: |e_i| / ref_i < {ALLOWABLE_DIMLESS:g}"),
               Line2D([], [], color="tab:blue", lw=0.7, label="the run"),
               Line2D([], [], color="tab:red", lw=1.3, label=f"its last {window:g} s (decide convergence)"),
               Line2D([], [], color="k", marker="o", ls="", ms=3.5, label="start"),
               Line2D([], [], color="tab:red", marker="s", ls="", mfc="none", ms=4, label="end")]
    fig.legend(handles=handles, loc="outside lower center", ncols=5, fontsize=8, frameon=False)
    refs = f"; {_ref_text(references)}" if references is not None else ""
    fig.suptitle(f"{title}\n(horizontal mode's x, yaw against vertical mode's z, pitch; each panel its own scale{refs})",
                 fontsize=10.5)
    return fig


# --- Fig 9: error norm against tilting duration -----------------------------------------

def error_norm_plot(records: Sequence[dict], title: str):
    """Fig 9 style: mean dimensionless error norm against tilting duration, one line per
    controller variant (law + switching policy); red crosses mark runs that did not converge."""
    from .sweep import variant_label

    fig = Figure(figsize=(7.5, 4.8))
    ax = fig.subplots()
    def variant(r):
        return r["controller"], r.get("switching_policy", "paper"), r.get("gains", "table1")

    finite = [r["mean_error_norm"] for r in records if np.isfinite(r["mean_error_norm"])]
    ceiling = 1.5 * max(finite) if finite else 1.0  # where diverged runs are drawn
    styles = ("o-", "s--", "^-", "v:", "D-.", "P-")
    for k, v in enumerate(dict.fromkeys(variant(r) for r in records)):
        rows = sorted((r for r in records if variant(r) == v), key=lambda r: r["tilt_duration"])
        durations = [r["tilt_duration"] * 1000 for r in rows]
        norms = [r["mean_error_norm"] if np.isfinite(r["mean_error_norm"]) else ceiling for r in rows]
        ax.plot(durations, norms, styles[k % len(styles)], label=variant_label(*v), alpha=0.85)
        for d, n, r in zip(durations, norms, rows):
            if not r["converged"]:
                ax.plot(d, n, "x", color="red", ms=9, mew=2)
    ax.plot([], [], "x", color="red", label="not converged")
    if any(not np.isfinite(r["mean_error_norm"]) for r in records):
        ax.axhline(ceiling, color="red", lw=0.6, ls=":", label="diverged (drawn here)")
    ax.set_xlabel("tilting duration [ms]")
    ax.set_ylabel("mean over the run of ||(|e_i| / ref_i)_i||_2")
    drawn = finite + ([ceiling] if len(finite) < len(records) else [])
    if drawn and min(drawn) > 0 and max(drawn) / min(drawn) >= 8:  # limit cycles and divergence: a wide range
        from matplotlib.ticker import FuncFormatter, LogLocator

        ax.set_yscale("log")
        ax.yaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
        plain = FuncFormatter(lambda value, _: f"{value:g}")
        ax.yaxis.set_major_formatter(plain)
        ax.yaxis.set_minor_formatter(plain)
    else:
        ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return fig


# --- Figs 6-8: time series --------------------------------------------------------------

def _configuration_strip(ax, runs: Sequence[tuple[str, SimulationResult, str]]) -> None:
    """One row per run (name, result, colour): vertical configuration in colour, tilts in
    grey, horizontal blank; each row named inside the axis, in its run's line colour."""
    for row, (name, result, colour) in enumerate(runs):
        t = np.asarray(result.t, dtype=float)
        if len(t) == 0:
            continue
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.01
        tilting = np.asarray(result.tilting, dtype=bool)
        vertical = (np.asarray(result.configuration) == 1) & ~tilting
        alive = np.ones(len(t), dtype=bool)
        if getattr(result, "diverged_at", None) is not None:  # nothing is flown after a divergence
            alive = t < result.diverged_at
            ax.plot([result.diverged_at], [row + 0.675], "x", color="tab:red", ms=7, mew=2)
        for mask, face in ((vertical & alive, VERTICAL_COLOUR), (tilting & alive, TILTING_COLOUR)):
            edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
            starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
            spans = [(t[a], (t[b - 1] + dt) - t[a]) for a, b in zip(starts, ends)]
            ax.broken_barh(spans, (row + 0.4, 0.55), facecolors=face, lw=0)
        ax.text(0.002, row + 0.37, name, transform=ax.get_yaxis_transform(), fontsize=7, color=colour,
                va="bottom", ha="left")
    ax.set_yticks([])
    ax.set_ylim(len(runs) + 0.05, 0.0)
    ax.set_ylabel("configuration")
    handles = [Patch(facecolor="white", edgecolor="0.5", label="horizontal"),
               Patch(color=VERTICAL_COLOUR, label="vertical"),
               Patch(color=TILTING_COLOUR, label="tilting (thrust off)")]
    if any(getattr(result, "diverged_at", None) is not None for _, result, _ in runs):
        handles.append(Line2D([], [], color="tab:red", marker="x", ls="", mew=2, label="diverged"))
    ax.legend(handles=handles, fontsize=7, ncols=len(handles), loc="lower right", bbox_to_anchor=(1.0, 1.0), frameon=False,
              borderaxespad=0.1)
    ax.grid(alpha=0.3, axis="x")


def _thrust_limit(ax, max_thrust: float, symmetric: bool) -> list:
    """The output stage's per-thruster limit, where the run has one: its line(s)."""
    if not np.isfinite(max_thrust):
        return []
    lines = [ax.axhline(max_thrust, color="tab:red", ls=":", lw=0.8, label=f"limit {max_thrust:g} N")]
    if symmetric:
        lines.append(ax.axhline(-max_thrust, color="tab:red", ls=":", lw=0.8))
    return lines


def time_series_plot(results: Mapping[str, SimulationResult], title: str, eta_d=None):
    """Figs 6-8 style: the six coordinates against time, one line per controller, on the
    allowable band (set point +- ref); below them each run's configuration (vertical,
    horizontal, tilting) and its largest thruster's |thrust| (log scale)."""
    runs = list(results.items())
    fig = Figure(figsize=(11, 12))
    grid = fig.add_gridspec(5, 2, height_ratios=(1, 1, 1, 0.25 + 0.2 * max(1, len(runs)), 0.9))
    first = fig.add_subplot(grid[0, 0])
    coordinates = [first] + [fig.add_subplot(grid[i % 3, i // 3], sharex=first) for i in range(1, 6)]
    strip = fig.add_subplot(grid[3, :], sharex=first)
    thrust = fig.add_subplot(grid[4, :], sharex=first)
    references, max_thrust, _ = _settings(runs[0][1] if runs else None)
    styles = {name: (f"C{k}", ("-", "-", "--", ":", "-.")[k % 5]) for k, (name, _) in enumerate(runs)}
    for index, ax in enumerate(coordinates):
        series = [result.eta[:, index] * _scale(index) for _, result in runs]
        for (name, result), values in zip(runs, series):
            colour, style = styles[name]
            ax.plot(result.t, values, lw=0.9, color=colour, ls=style, label=LABELS.get(name, name))
        _coordinate_axis(ax, index, series, eta_d, references[index])
        ax.tick_params(labelbottom=False)
    _configuration_strip(strip, [(LABELS.get(name, name), result, styles[name][0]) for name, result in runs])
    strip.tick_params(labelbottom=False)
    for name, result in runs:
        colour, style = styles[name]
        largest = np.max(np.abs(result.thrust), axis=1)
        largest = np.where(largest > 0.0, largest, np.nan)  # thrust off (tilting): a gap, not a drop
        thrust.plot(result.t, largest, lw=0.7, color=colour, ls=style, alpha=0.9)
    if _thrust_limit(thrust, max_thrust, symmetric=False):
        thrust.legend(fontsize=7, loc="upper right")
    # Log: the spikes at each switch, the small holding thrusts and an off-scale command near
    # a divergence all stay legible; zero (thrust off while tilting) is left out.
    thrust.set_yscale("log")
    peaks = [np.nanmax(np.abs(result.thrust)) for _, result in runs if np.isfinite(result.thrust).any()]
    thrust.set_ylim(0.01, max([1.0] + [2.0 * p for p in peaks if np.isfinite(p)]))
    thrust.set_ylabel("largest thrust\nmax_i |f_i| [N]")
    thrust.set_xlabel("t [s]")
    thrust.grid(alpha=0.3)
    handles, labels = first.get_legend_handles_labels()
    if eta_d is not None:
        handles += [Line2D([], [], color="k", ls="--", lw=0.7), Patch(color=ALLOWABLE_COLOUR)]
        labels += ["set point", "allowable: |e_i| < ref_i"]
    fig.suptitle(f"{title}\n{_ref_text(references)}", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.legend(handles, labels, loc="upper center", ncols=min(len(labels), 6), fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.955))
    return fig


def run_plot(result: SimulationResult, title: str, eta_d=None):
    """One run in full, one quantity per axis: the six coordinates on their allowable
    bands, the four thrusts, the tilt angle (tilts shaded), the six |e_i| / ref_i and
    their 2-norm (the convergence window shaded)."""
    references, max_thrust, window = _settings(result)
    t = np.asarray(result.t, dtype=float)
    fig = Figure(figsize=(12, 12.5))
    axes = fig.subplots(5, 2, sharex=True)
    for index in range(6):
        ax = axes[index % 3, index // 3]
        values = result.eta[:, index] * _scale(index)
        ax.plot(t, values, lw=0.9)
        _coordinate_axis(ax, index, [values], eta_d, references[index])

    def shade_tilts(ax):
        tilting = np.asarray(result.tilting, dtype=bool)
        if len(t) and tilting.any():
            ax.fill_between(t, 0, 1, where=tilting, transform=ax.get_xaxis_transform(), color="0.9", lw=0,
                            step="post", zorder=0)

    ax = axes[3, 0]
    shade_tilts(ax)
    lines = ax.plot(t, result.thrust, lw=0.7)
    limit = _thrust_limit(ax, max_thrust, symmetric=True)[:1]
    ax.set_ylabel("thrust f_i [N]")
    ax.legend(lines + limit, [f"f{i + 1}" for i in range(len(lines))] + [ln.get_label() for ln in limit],
              fontsize=7, ncols=5, loc="upper right")
    ax.grid(alpha=0.3)
    ax = axes[3, 1]
    shade_tilts(ax)
    ax.plot(t, np.degrees(result.alpha), lw=0.9, color="tab:purple")
    ax.set_yticks([0, 45, 90])
    ax.set_ylim(-8, 98)
    ax.set_ylabel("tilt angle alpha [deg]")
    ax.legend(handles=[Patch(color="0.9", label="tilting (thrust off)")], fontsize=7, loc="center right")
    ax.grid(alpha=0.3)

    floor = 1e-3
    d = np.asarray(result.dimless, dtype=float)
    start = _window_start(result, window)
    ax = axes[4, 0]
    ax.axhspan(floor, ALLOWABLE_DIMLESS, color=ALLOWABLE_COLOUR, lw=0, zorder=0)
    ax.axvspan(start, t[-1] if len(t) else start, color="tab:orange", alpha=0.12, lw=0, zorder=0)
    for i in range(6):
        ax.plot(t, np.maximum(d[:, i], floor), lw=0.8, label=NAMES[i])
    ax.set_yscale("log")
    top = np.nanmax(d[np.isfinite(d)]) if np.isfinite(d).any() else 1.0
    ax.set_ylim(floor, max(10.0, 1.5 * top))
    ax.set_ylabel("|e_i| / ref_i")
    ax.legend(fontsize=7, ncols=6, loc="upper right")
    ax.grid(alpha=0.3, which="major")
    ax = axes[4, 1]
    ax.axvspan(start, t[-1] if len(t) else start, color="tab:orange", alpha=0.12, lw=0, zorder=0,
               label=f"last {window:g} s: converged iff every |e_i| / ref_i < {ALLOWABLE_DIMLESS:g}")
    norm = result.error_norm
    ax.plot(t, norm, lw=0.9, color="k")
    if np.isfinite(norm).any():
        ax.axhline(float(np.mean(norm)), color="k", ls=":", lw=0.8, label=f"mean {np.mean(norm):.3g}")
    ax.set_ylim(bottom=0)
    ax.set_ylabel("||(|e_i| / ref_i)_i||_2")
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"{title}\n{_ref_text(references)}; grey bands: allowable (|e_i| < ref_i), dashed: set point",
                 fontsize=11)
    fig.tight_layout()
    return fig


# --- the sweep's files ------------------------------------------------------------------

def sweep_figures(results, scenario: str) -> dict:
    """File name -> Figure for a sweep's CaseResults (tturt sweep --out): one Fig 5 per
    variant, Fig 9, and one time series per tilting duration. File names never collide:
    durations that differ (to the microsecond) get different names."""
    from .sweep import duration_tag, variant_key, variant_label

    records = [r.record() for r in results]
    eta_d = results[0].result.spec.scenario_of().eta_d  # the set point of every case
    figures = {}
    for variant in dict.fromkeys(r.case.variant for r in results):
        runs = {r.case.tilt_duration: r.result for r in results if r.case.variant == variant}
        figures[f"fig5_phase_{variant_key(*variant)}.png"] = phase_plot(
            runs, f"{variant_label(*variant)}: dimensionless errors ({scenario} scenario)")
    figures["fig9_error_norm.png"] = error_norm_plot(records, f"Error norm vs tilting duration ({scenario})")
    for duration in sorted({r.case.tilt_duration for r in results}):
        runs = {variant_label(*r.case.variant): r.result for r in results if r.case.tilt_duration == duration}
        figures[f"timeseries_{duration_tag(duration)}.png"] = time_series_plot(
            runs, f"Tilting duration {duration_label(duration)} ({scenario})", eta_d)
    return figures
