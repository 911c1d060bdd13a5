"""Figures in the style of the paper's Figs 5-9. Each function returns a matplotlib
Figure; saving it is the caller's business (the CLI). Figures are made without pyplot,
so they need no display and leave the user's backend alone."""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from .simulation import ALLOWABLE_DIMLESS, SimulationResult

LABELS = {"pd": "PD", "pdsmc": "PD-SMC"}
COORDINATES = ("x [m]", "y [m]", "z [m]", "roll [deg]", "pitch [deg]", "yaw [deg]")


def _allowable_circle(ax) -> None:
    theta = np.linspace(0.0, np.pi / 2, 100)
    ax.fill_between(ALLOWABLE_DIMLESS * np.cos(theta), ALLOWABLE_DIMLESS * np.sin(theta),
                    color="0.85", zorder=0, label="allowable (< 1)")


def phase_plot(results: Mapping[float, SimulationResult], title: str):
    """Fig 5 style: dimensionless x vs z and yaw vs pitch, one curve per tilt duration."""
    fig = Figure(figsize=(11, 5))
    axes = fig.subplots(1, 2)
    pairs = (((0, 2), "x", "z"), ((5, 4), "yaw", "pitch"))
    for ax, ((i, j), xi, yj) in zip(axes, pairs):
        _allowable_circle(ax)
        for duration, result in sorted(results.items()):
            d = result.dimless
            ax.plot(d[:, i], d[:, j], lw=0.8, label=f"{duration * 1000:.0f} ms")
            ax.plot(d[0, i], d[0, j], "ko", ms=4)
        ax.set_xlabel(f"dimensionless {xi} error (horizontal mode)")
        ax.set_ylabel(f"dimensionless {yj} error (vertical mode)")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    limit = max(3.5, min(12.0, max(np.nanmax(r.dimless[:, [0, 2, 4, 5]]) for r in results.values())))
    for ax in axes:
        ax.set_xlim(0, limit)
        ax.set_ylim(0, limit)
        ax.set_aspect("equal")
    axes[0].legend(loc="upper right", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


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
    ax.set_ylabel("mean of ||(|e_i| / ref_i)||_2 over the run")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def time_series_plot(results: Mapping[str, SimulationResult], title: str, eta_d=None):
    """Figs 6-8 style: the six coordinates against time, one line per controller."""
    fig = Figure(figsize=(11, 8))
    axes = fig.subplots(3, 2, sharex=True)
    for index, ax in enumerate(axes.T.flat):
        scale = 1.0 if index < 3 else 180.0 / np.pi
        for name, result in results.items():
            ax.plot(result.t, result.eta[:, index] * scale, lw=0.9, label=LABELS.get(name, name))
        if eta_d is not None:
            ax.axhline(eta_d[index] * scale, color="k", ls="--", lw=0.7, label="set point")
        ax.set_ylabel(COORDINATES[index])
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def run_plot(result: SimulationResult, title: str, eta_d=None):
    """One run in full: coordinates, dimensionless errors, thrust and tilt angle."""
    fig = Figure(figsize=(12, 10))
    axes = fig.subplots(4, 2, sharex=True)
    for index in range(6):
        ax = axes[index % 3, index // 3]
        scale = 1.0 if index < 3 else 180.0 / np.pi
        ax.plot(result.t, result.eta[:, index] * scale, lw=0.9)
        if eta_d is not None:
            ax.axhline(eta_d[index] * scale, color="k", ls="--", lw=0.7)
        ax.set_ylabel(COORDINATES[index])
        ax.grid(alpha=0.3)
    ax = axes[3, 0]
    ax.plot(result.t, result.thrust, lw=0.7)
    ax.set_ylabel("thrust [N]")
    ax.legend([f"f{i + 1}" for i in range(4)], fontsize=7, ncol=4)
    ax.grid(alpha=0.3)
    ax = axes[3, 1]
    ax.plot(result.t, np.degrees(result.alpha), lw=0.9, label="tilt angle [deg]")
    ax.plot(result.t, result.error_norm * 10.0, lw=0.7, label="10 x dimensionless error norm")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    return fig
