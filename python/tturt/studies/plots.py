"""Figures in the style of the paper's Figs 5-9. Each figure is two steps: a *model* (what
each panel shows: its lines, band, limits and labels, as plain data: `Panel`, `Strip`,
`PhaseBlock`) computed from the runs, and a *drawing* of that model onto a matplotlib
Figure (`draw`). The public functions return the Figure; saving it is the caller's business
(the CLI). Figures are made without pyplot, so they need no display and leave the user's
backend alone. Tests check the models; one test checks that `draw` renders what a panel says.

Conventions of every figure here: one quantity per axis, labelled with its unit; the
dimensionless errors are written as what they are, |e_i| / ref_i (ref = 0.1 m for
positions, 10 deg for angles: the controller's references); the allowable region
(|e_i| < ref_i, i.e. |e_i| / ref_i < 1) is shaded; and an axis never spans less than
its allowable band, so numerical noise (1e-15 m in a DOF that does not move) is drawn
as the flat line it is instead of being autoscaled into apparent motion."""
from __future__ import annotations

import dataclasses
from typing import Mapping, Optional, Sequence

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
#: The y labels of run_plot's panels besides the coordinates (their keys in run_panels).
THRUST_LABEL = "thrust f_i [N]"
ALPHA_LABEL = "tilt angle alpha [deg]"
DIMLESS_LABEL = "|e_i| / ref_i"
NORM_LABEL = "||(|e_i| / ref_i)_i||_2"
LARGEST_THRUST_LABEL = "largest thrust\nmax_i |f_i| [N]"


# --- the model ------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Line:
    """A series: `style` is its line style ('-', '--', ':', '' for points alone), `marker`
    its points' ('o', 's', 'x'; None for none), `hollow` markers without a face."""
    x: np.ndarray
    y: np.ndarray
    label: Optional[str] = None
    colour: Optional[str] = None
    style: str = "-"
    width: float = 0.9
    marker: Optional[str] = None
    size: Optional[float] = None
    hollow: bool = False
    alpha: float = 1.0


@dataclasses.dataclass(frozen=True)
class Rule:
    """A horizontal line across the panel (a set point, a limit, a mean)."""
    y: float
    label: Optional[str] = None
    colour: str = "k"
    style: str = "--"
    width: float = 0.7


@dataclasses.dataclass(frozen=True)
class Spans:
    """Shaded intervals of the x axis (tilts, the convergence window), full height."""
    intervals: tuple  # ((start, end), ...)
    colour: str
    alpha: float = 1.0
    label: Optional[str] = None


@dataclasses.dataclass(frozen=True)
class Panel:
    """One axis: what it draws and how it is scaled. `band` is the shaded allowable range of
    y; `disc` the radius of a shaded quarter disc at the origin (the phase plot's allowable
    region); `legend` the legend's keyword arguments, None for no legend; `plain_log` a log
    axis labelled in plain numbers, minor ticks at 2 and 5."""
    ylabel: str
    xlabel: str = ""
    title: str = ""
    lines: tuple = ()
    rules: tuple = ()
    spans: tuple = ()
    band: Optional[tuple] = None
    disc: Optional[float] = None
    xlim: Optional[tuple] = None
    ylim: Optional[tuple] = None
    yscale: str = "linear"
    yticks: Optional[tuple] = None
    equal: bool = False
    plain_log: bool = False
    fontsize: Optional[float] = None
    legend: Optional[dict] = None


@dataclasses.dataclass(frozen=True)
class StripRow:
    """One run's row of the configuration strip: (start, end) intervals in seconds."""
    name: str
    colour: str
    vertical: tuple
    tilting: tuple
    diverged_at: Optional[float] = None


@dataclasses.dataclass(frozen=True)
class Strip:
    rows: tuple


@dataclasses.dataclass(frozen=True)
class PhaseBlock:
    """One tilting duration of the phase plot: its title line and its two panels."""
    title: str
    colour: str
    panels: tuple


# --- drawing a model ------------------------------------------------------------------

def draw(ax, panel: Panel) -> None:
    """Renders a panel onto a matplotlib axis, in the order: shading, rules, lines."""
    if panel.band is not None:
        ax.axhspan(*panel.band, color=ALLOWABLE_COLOUR, lw=0, zorder=0)
    if panel.disc is not None:
        theta = np.linspace(0.0, np.pi / 2, 100)
        ax.fill_between(panel.disc * np.cos(theta), panel.disc * np.sin(theta), color=ALLOWABLE_COLOUR, lw=0,
                        zorder=0)
    for s in panel.spans:
        for start, end in s.intervals:
            ax.axvspan(start, end, color=s.colour, alpha=s.alpha, lw=0, zorder=0)
    for r in panel.rules:
        ax.axhline(r.y, color=r.colour, ls=r.style, lw=r.width, label=r.label, zorder=1)
    for ln in panel.lines:
        kwargs = dict(color=ln.colour, alpha=ln.alpha, label=ln.label, ls=ln.style, lw=ln.width, marker=ln.marker,
                      ms=ln.size)
        if ln.marker == "x":
            kwargs["mew"] = 2
        if ln.hollow:
            kwargs.update(mfc="none", mec=ln.colour, mew=1.2)
        ax.plot(ln.x, ln.y, **{k: v for k, v in kwargs.items() if v is not None})
    if panel.yscale != "linear":
        ax.set_yscale(panel.yscale)
    if panel.plain_log:
        from matplotlib.ticker import FuncFormatter, LogLocator

        ax.yaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
        plain = FuncFormatter(lambda value, _: f"{value:g}")
        ax.yaxis.set_major_formatter(plain)
        ax.yaxis.set_minor_formatter(plain)
    if panel.xlim is not None:
        ax.set_xlim(*panel.xlim)
    if panel.ylim is not None:
        ax.set_ylim(*panel.ylim)
    if panel.yticks is not None:
        ax.set_yticks(panel.yticks)
    if panel.equal:
        ax.set_aspect("equal")
    ax.set_ylabel(panel.ylabel, fontsize=panel.fontsize)
    if panel.xlabel:
        ax.set_xlabel(panel.xlabel, fontsize=panel.fontsize)
    if panel.title:
        ax.set_title(panel.title)
    if panel.fontsize:
        ax.tick_params(labelsize=panel.fontsize - 1)
    ax.grid(alpha=0.3, which="both" if panel.plain_log else "major")
    if panel.legend is not None:
        handles, _ = ax.get_legend_handles_labels()
        handles += [Patch(color=s.colour, alpha=s.alpha, label=s.label) for s in panel.spans if s.label]
        ax.legend(handles=handles, **panel.legend)


def draw_strip(ax, strip: Strip) -> None:
    """One row per run: vertical configuration in colour, tilts in grey, horizontal blank;
    each row named inside the axis, in its run's line colour."""
    for row, r in enumerate(strip.rows):
        if r.diverged_at is not None:
            ax.plot([r.diverged_at], [row + 0.675], "x", color="tab:red", ms=7, mew=2)
        for intervals, face in ((r.vertical, VERTICAL_COLOUR), (r.tilting, TILTING_COLOUR)):
            ax.broken_barh([(a, b - a) for a, b in intervals], (row + 0.4, 0.55), facecolors=face, lw=0)
        ax.text(0.002, row + 0.37, r.name, transform=ax.get_yaxis_transform(), fontsize=7, color=r.colour,
                va="bottom", ha="left")
    ax.set_yticks([])
    ax.set_ylim(len(strip.rows) + 0.05, 0.0)
    ax.set_ylabel("configuration")
    handles = [Patch(facecolor="white", edgecolor="0.5", label="horizontal"),
               Patch(color=VERTICAL_COLOUR, label="vertical"),
               Patch(color=TILTING_COLOUR, label="tilting (thrust off)")]
    if any(r.diverged_at is not None for r in strip.rows):
        handles.append(Line2D([], [], color="tab:red", marker="x", ls="", mew=2, label="diverged"))
    ax.legend(handles=handles, fontsize=7, ncols=len(handles), loc="lower right", bbox_to_anchor=(1.0, 1.0),
              frameon=False, borderaxespad=0.1)
    ax.grid(alpha=0.3, axis="x")


@dataclasses.dataclass(frozen=True)
class FigureModel:
    """A figure's content: its title, its panels by y label (in drawing order), and the
    configuration strip or the phase plot's blocks where it has them."""
    title: str
    panels: dict = dataclasses.field(default_factory=dict)
    strip: Optional[Strip] = None
    blocks: tuple = ()
    window: float = CONVERGENCE_WINDOW  # the convergence window the figure marks, s


# --- what a run says about itself -----------------------------------------------------

def duration_label(seconds: float) -> str:
    """'300 ms', '300.4 ms': whole milliseconds without decimals, else to the microsecond
    (the sweep's resolution), so two distinct durations never share a label."""
    from .sweep import milliseconds

    return f"{milliseconds(seconds)} ms"


def _settings(result: Optional[SimulationResult]):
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


def _window_start(result: SimulationResult, window: float) -> float:
    return float(result.t[-1]) - window if len(result.t) else 0.0


def intervals(t, mask) -> tuple:
    """The (start, end) intervals in which `mask` holds, each sample lasting one step."""
    t = np.asarray(t, dtype=float)
    mask = np.asarray(mask, dtype=bool)
    if len(t) == 0:
        return ()
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.01
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return tuple((float(t[a]), float(t[b - 1] + dt)) for a, b in zip(starts, ends))


def coordinate_panel(index: int, lines: Sequence[Line], eta_d, reference: float) -> Panel:
    """A coordinate's panel: the allowable band eta_d +- ref shaded, the set point drawn, and
    limits spanning the data and at least MIN_HALF_SPAN_REFS refs around the set point (or
    around the data's middle without one)."""
    scale = _scale(index)
    values = np.concatenate([np.asarray(ln.y, dtype=float)[np.isfinite(ln.y)] for ln in lines] + [np.zeros(0)])
    lo, hi = (float(values.min()), float(values.max())) if values.size else (0.0, 0.0)
    band, rules = None, ()
    if eta_d is not None:
        centre = eta_d[index] * scale
        band = (centre - reference * scale, centre + reference * scale)
        rules = (Rule(centre),)
    else:
        centre = 0.5 * (lo + hi)
    half = MIN_HALF_SPAN_REFS * reference * scale
    lo, hi = min(lo, centre - half), max(hi, centre + half)
    pad = 0.05 * (hi - lo)
    return Panel(COORDINATES[index], lines=tuple(lines), rules=rules, band=band, ylim=(lo - pad, hi + pad))


def _limit_rules(max_thrust: float, symmetric: bool) -> tuple:
    """The output stage's per-thruster limit, where the run has one."""
    if not np.isfinite(max_thrust):
        return ()
    rules = (Rule(max_thrust, f"limit {max_thrust:g} N", "tab:red", ":", 0.8),)
    return rules + ((Rule(-max_thrust, None, "tab:red", ":", 0.8),) if symmetric else ())


# --- Fig 5: phase plots -----------------------------------------------------------------

PHASE_PAIRS = ((0, 2), (5, 4))  # the horizontal mode's DOF against the vertical mode's


def phase_model(results: Mapping[float, SimulationResult], title: str) -> FigureModel:
    """Per tilting duration, |e_x|/ref_x against |e_z|/ref_z and |e_yaw|/ref_yaw against
    |e_pitch|/ref_pitch, each panel on its own scale; the last convergence window in red."""
    blocks, references, window = [], None, CONVERGENCE_WINDOW
    for duration, result in sorted(results.items()):
        references, _, window = _settings(result)
        d = result.dimless
        late = result.t >= _window_start(result, window) - 1e-9
        finite = d[np.all(np.isfinite(d), axis=1)]
        panels = []
        for i, j in PHASE_PAIRS:
            limit = 1.08 * max(3.0, float(np.max(finite[:, [i, j]])) if len(finite) else 3.0)
            lines = [Line(d[~late, i], d[~late, j], colour="tab:blue", width=0.7),
                     Line(d[late, i], d[late, j], colour="tab:red", width=1.3),
                     Line(d[:1, i], d[:1, j], colour="k", style="", marker="o", size=3.5)]
            if len(finite):
                lines.append(Line(finite[-1:, i], finite[-1:, j], colour="tab:red", style="", marker="s", size=4,
                                  hollow=True))
            # a DOF that stays at 0 is drawn off the spine, visibly
            panels.append(Panel(f"|e_{NAMES[j]}| / ref_{NAMES[j]}", f"|e_{NAMES[i]}| / ref_{NAMES[i]}",
                                lines=tuple(lines), disc=ALLOWABLE_DIMLESS, xlim=(-0.03 * limit, limit),
                                ylim=(-0.03 * limit, limit), equal=True, fontsize=8))
        if result.diverged:
            status, colour = f"diverged at {result.diverged_at:g} s", "tab:red"
        elif result.converged:
            status, colour = "converged", "black"
        else:
            status, colour = f"not converged (final max {result.final_max_dimless:.2g})", "tab:red"
        blocks.append(PhaseBlock(f"{duration_label(duration)}: {status}, {result.switches} switches", colour,
                                 tuple(panels)))
    refs = f"; {_ref_text(references)}" if references is not None else ""
    return FigureModel(f"{title}\n(horizontal mode's x, yaw against vertical mode's z, pitch; each panel its own "
                       f"scale{refs})", blocks=tuple(blocks), window=window)


def phase_plot(results: Mapping[float, SimulationResult], title: str):
    """Fig 5 style, as small multiples (phase_model): a block of two panels per duration."""
    model = phase_model(results, title)
    n = max(1, len(model.blocks))
    columns = min(n, 3)
    rows = -(-n // columns)
    fig = Figure(figsize=(5.2 * columns, 2.65 * rows + 1.0), layout="constrained")
    subfigures = np.atleast_1d(fig.subfigures(rows, columns, squeeze=False).ravel())
    for sub, block in zip(subfigures, model.blocks):
        for ax, panel in zip(sub.subplots(1, 2), block.panels):
            draw(ax, panel)
        sub.suptitle(block.title, fontsize=9.5, color=block.colour)
    for sub in subfigures[len(model.blocks):]:
        sub.set_visible(False)
    window = model.window
    handles = [Patch(color=ALLOWABLE_COLOUR, label=f"allowable: |e_i| / ref_i < {ALLOWABLE_DIMLESS:g}"),
               Line2D([], [], color="tab:blue", lw=0.7, label="the run"),
               Line2D([], [], color="tab:red", lw=1.3, label=f"its last {window:g} s (decide convergence)"),
               Line2D([], [], color="k", marker="o", ls="", ms=3.5, label="start"),
               Line2D([], [], color="tab:red", marker="s", ls="", mfc="none", ms=4, label="end")]
    fig.legend(handles=handles, loc="outside lower center", ncols=5, fontsize=8, frameon=False)
    fig.suptitle(model.title, fontsize=10.5)
    return fig


# --- Fig 9: error norm against tilting duration -----------------------------------------

NORM_STYLES = (("o", "-"), ("s", "--"), ("^", "-"), ("v", ":"), ("D", "-."), ("P", "-"))
MEAN_NORM_LABEL = "mean over the run of ||(|e_i| / ref_i)_i||_2"


def error_norm_model(records: Sequence[dict], title: str) -> FigureModel:
    """Mean dimensionless error norm against tilting duration, one line per controller
    variant; runs that did not converge crossed, diverged ones drawn at a ceiling."""
    from .sweep import variant_label

    def variant(r):
        return r["controller"], r.get("switching_policy", "paper"), r.get("gains", "table1")

    finite = [r["mean_error_norm"] for r in records if np.isfinite(r["mean_error_norm"])]
    ceiling = 1.5 * max(finite) if finite else 1.0  # where diverged runs are drawn
    lines, crossed = [], []
    for k, v in enumerate(dict.fromkeys(variant(r) for r in records)):
        rows = sorted((r for r in records if variant(r) == v), key=lambda r: r["tilt_duration"])
        durations = np.array([r["tilt_duration"] * 1000 for r in rows])
        norms = np.array([r["mean_error_norm"] if np.isfinite(r["mean_error_norm"]) else ceiling for r in rows])
        marker, style = NORM_STYLES[k % len(NORM_STYLES)]
        lines.append(Line(durations, norms, variant_label(*v), None, style, 1.5, marker, alpha=0.85))
        crossed += [(d, n) for d, n, r in zip(durations, norms, rows) if not r["converged"]]
    x, y = (np.array(c, dtype=float) for c in zip(*crossed)) if crossed else (np.zeros(0), np.zeros(0))
    lines.append(Line(x, y, "not converged", "red", "", marker="x", size=9))
    rules = ()
    if any(not np.isfinite(r["mean_error_norm"]) for r in records):
        rules = (Rule(ceiling, "diverged (drawn here)", "red", ":", 0.6),)
    drawn = finite + ([ceiling] if len(finite) < len(records) else [])
    wide = bool(drawn) and min(drawn) > 0 and max(drawn) / min(drawn) >= 8  # limit cycles and divergence
    panel = Panel(MEAN_NORM_LABEL, "tilting duration [ms]", title=title, lines=tuple(lines), rules=rules,
                  yscale="log" if wide else "linear", plain_log=wide, ylim=None if wide else (0, None),
                  legend={"fontsize": 8})
    return FigureModel(title, {MEAN_NORM_LABEL: panel})


def error_norm_plot(records: Sequence[dict], title: str):
    """Fig 9 style (error_norm_model)."""
    model = error_norm_model(records, title)
    fig = Figure(figsize=(7.5, 4.8))
    draw(fig.subplots(), model.panels[MEAN_NORM_LABEL])
    fig.tight_layout()
    return fig


# --- Figs 6-8: time series --------------------------------------------------------------

def strip_row(name: str, result: SimulationResult, colour: str) -> StripRow:
    """A run's configuration over time; nothing is flown after a divergence."""
    t = np.asarray(result.t, dtype=float)
    tilting = np.asarray(result.tilting, dtype=bool)
    vertical = (np.asarray(result.configuration) == 1) & ~tilting
    diverged_at = getattr(result, "diverged_at", None)
    alive = t < diverged_at if diverged_at is not None else np.ones(len(t), dtype=bool)
    return StripRow(name, colour, intervals(t, vertical & alive), intervals(t, tilting & alive), diverged_at)


def time_series_model(results: Mapping[str, SimulationResult], title: str, eta_d=None) -> FigureModel:
    """The six coordinates against time, one line per controller, on the allowable band;
    each run's configuration; its largest thruster's |thrust| on a log scale, with a gap
    where the thrust is off (tilting) rather than a drop to zero."""
    runs = list(results.items())
    references, max_thrust, _ = _settings(runs[0][1] if runs else None)
    styles = {name: (f"C{k}", ("-", "-", "--", ":", "-.")[k % 5]) for k, (name, _) in enumerate(runs)}
    panels = {}
    for index in range(6):
        lines = [Line(r.t, r.eta[:, index] * _scale(index), LABELS.get(name, name), *styles[name])
                 for name, r in runs]
        panels[COORDINATES[index]] = coordinate_panel(index, lines, eta_d, references[index])
    thrusts = []
    for name, r in runs:
        largest = np.max(np.abs(r.thrust), axis=1)
        thrusts.append(Line(r.t, np.where(largest > 0.0, largest, np.nan), None, *styles[name], width=0.7,
                            alpha=0.9))
    rules = _limit_rules(max_thrust, symmetric=False)
    peaks = [np.nanmax(np.abs(r.thrust)) for _, r in runs if np.isfinite(r.thrust).any()]
    # Log: the spikes at each switch, the small holding thrusts and an off-scale command near
    # a divergence all stay legible.
    panels[LARGEST_THRUST_LABEL] = Panel(
        LARGEST_THRUST_LABEL, "t [s]", lines=tuple(thrusts), rules=rules, yscale="log",
        ylim=(0.01, max([1.0] + [2.0 * p for p in peaks if np.isfinite(p)])),
        legend={"fontsize": 7, "loc": "upper right"} if rules else None)
    strip = Strip(tuple(strip_row(LABELS.get(name, name), r, styles[name][0]) for name, r in runs))
    return FigureModel(f"{title}\n{_ref_text(references)}", panels, strip)


def time_series_plot(results: Mapping[str, SimulationResult], title: str, eta_d=None):
    """Figs 6-8 style (time_series_model): the coordinates in two columns, the strip and
    the thrust below."""
    model = time_series_model(results, title, eta_d)
    fig = Figure(figsize=(11, 12))
    grid = fig.add_gridspec(5, 2, height_ratios=(1, 1, 1, 0.25 + 0.2 * max(1, len(model.strip.rows)), 0.9))
    first = fig.add_subplot(grid[0, 0])
    coordinates = [first] + [fig.add_subplot(grid[i % 3, i // 3], sharex=first) for i in range(1, 6)]
    strip = fig.add_subplot(grid[3, :], sharex=first)
    thrust = fig.add_subplot(grid[4, :], sharex=first)
    for ax, name in zip(coordinates, COORDINATES):
        draw(ax, model.panels[name])
        ax.tick_params(labelbottom=False)
    draw_strip(strip, model.strip)
    strip.tick_params(labelbottom=False)
    draw(thrust, model.panels[LARGEST_THRUST_LABEL])
    handles, labels = first.get_legend_handles_labels()
    if eta_d is not None:
        handles += [Line2D([], [], color="k", ls="--", lw=0.7), Patch(color=ALLOWABLE_COLOUR)]
        labels += ["set point", "allowable: |e_i| < ref_i"]
    fig.suptitle(model.title, fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.legend(handles, labels, loc="upper center", ncols=min(len(labels), 6), fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.955))
    return fig


# --- tturt simulate's figure --------------------------------------------------------------

DIMLESS_FLOOR = 1e-3  # |e_i| / ref_i is drawn from here up (log)


def run_model(result: SimulationResult, title: str, eta_d=None) -> FigureModel:
    """One run in full, one quantity per panel: the six coordinates on their allowable
    bands, the four thrusts, the tilt angle (tilts shaded), the six |e_i| / ref_i and
    their 2-norm (the convergence window shaded)."""
    references, max_thrust, window = _settings(result)
    t = np.asarray(result.t, dtype=float)
    panels = {name: coordinate_panel(i, [Line(t, result.eta[:, i] * _scale(i))], eta_d, references[i])
              for i, name in enumerate(COORDINATES)}
    tilts = intervals(t, result.tilting)
    thrusts = tuple(Line(t, result.thrust[:, k], f"f{k + 1}", width=0.7) for k in range(result.thrust.shape[1]))
    panels[THRUST_LABEL] = Panel(THRUST_LABEL, lines=thrusts, rules=_limit_rules(max_thrust, symmetric=True),
                                 spans=(Spans(tilts, "0.9"),), legend={"fontsize": 7, "ncols": 5, "loc": "upper right"})
    panels[ALPHA_LABEL] = Panel(ALPHA_LABEL, lines=(Line(t, np.degrees(result.alpha), colour="tab:purple"),),
                                spans=(Spans(tilts, "0.9", label="tilting (thrust off)"),), yticks=(0, 45, 90),
                                ylim=(-8, 98), legend={"fontsize": 7, "loc": "center right"})
    d = np.asarray(result.dimless, dtype=float)
    end = float(t[-1]) if len(t) else _window_start(result, window)
    last = (_window_start(result, window), end)
    top = np.nanmax(d[np.isfinite(d)]) if np.isfinite(d).any() else 1.0
    panels[DIMLESS_LABEL] = Panel(
        DIMLESS_LABEL, "t [s]", lines=tuple(Line(t, np.maximum(d[:, i], DIMLESS_FLOOR), NAMES[i], width=0.8)
                                            for i in range(6)),
        band=(DIMLESS_FLOOR, ALLOWABLE_DIMLESS), spans=(Spans((last,), "tab:orange", 0.12),), yscale="log",
        ylim=(DIMLESS_FLOOR, max(10.0, 1.5 * top)), legend={"fontsize": 7, "ncols": 6, "loc": "upper right"})
    norm = np.asarray(result.error_norm, dtype=float)
    mean = (Rule(float(np.mean(norm)), f"mean {np.mean(norm):.3g}", "k", ":", 0.8),) if np.isfinite(norm).any() else ()
    panels[NORM_LABEL] = Panel(
        NORM_LABEL, "t [s]", lines=(Line(t, norm, colour="k"),), rules=mean, ylim=(0, None),
        spans=(Spans((last,), "tab:orange", 0.12,
                     f"last {window:g} s: converged iff every |e_i| / ref_i < {ALLOWABLE_DIMLESS:g}"),),
        legend={"fontsize": 7, "loc": "upper right"})
    return FigureModel(f"{title}\n{_ref_text(references)}; grey bands: allowable (|e_i| < ref_i), dashed: set point",
                       panels)


RUN_LAYOUT = {THRUST_LABEL: (3, 0), ALPHA_LABEL: (3, 1), DIMLESS_LABEL: (4, 0), NORM_LABEL: (4, 1),
              **{name: (i % 3, i // 3) for i, name in enumerate(COORDINATES)}}


def run_plot(result: SimulationResult, title: str, eta_d=None):
    """One run in full (run_model), five rows of two panels."""
    model = run_model(result, title, eta_d)
    fig = Figure(figsize=(12, 12.5))
    axes = fig.subplots(5, 2, sharex=True)
    for name, panel in model.panels.items():
        draw(axes[RUN_LAYOUT[name]], panel)
    fig.suptitle(model.title, fontsize=11)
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
