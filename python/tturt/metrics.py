"""The metrics of a run, one implementation for every way a run is recorded.

`tturt.simulate` (the core computes them during the run, over every tick), the SIL's
report (the states it heard over LCM) and an LCM log (`RunLog.metrics()`) all come
here: the same two steps, on arrays.

1. **The run's ticks** (`run_window`): a run recorded over LCM holds states from before
   the set point was sent and after the controller stopped. The run is the states whose
   utime (the sender's clock: the simulated time in a lockstep SIL, the monotonic clock
   in a fixed-rate one) lies in ``[start, start + duration)``, start being the run's
   first set point; their time is ``(utime - start) * 1e-6`` s.
2. **The metrics of those ticks** (`run_metrics`), by the core's MetricsAccumulator, the
   very code `tturt.simulate` runs:

   - ``d_k = |e_i| / ref_i``: the dimensionless errors of tick k (`dimensionless_errors`;
     0.1 m and 10 deg, angles wrapped);
   - ``converged``: ``max_i d_k,i < ALLOWABLE_DIMLESS`` (1) for every tick with
     ``t_k >= t_last - CONVERGENCE_WINDOW + 1e-12`` (the last 10 s); false after a
     divergence, with no ticks, or with none in the window;
   - ``final_max_dimless``: ``max_i d_last,i`` (inf after a divergence);
   - ``mean_error_norm``: ``mean_k |d_k|_2`` over every tick (the paper's Fig 9 measure;
     inf after a divergence);
   - ``switches``: configuration changes (tilts started), counted by whoever recorded them.

docs/logs.md has the definitions and what each recorder counts.
"""
from __future__ import annotations

import functools
from typing import Sequence

import numpy as np

from . import _core

#: A run has converged when every dimensionless error stays below this ...
ALLOWABLE_DIMLESS = 1.0
#: ... over the last this many seconds of the run (or the whole run if shorter).
CONVERGENCE_WINDOW = 10.0
#: The keys of a metrics dict, in order.
METRIC_KEYS = ("converged", "final_max_dimless", "mean_error_norm", "switches", "diverged", "diverged_at")


def dimensionless_errors(eta, eta_d) -> np.ndarray:
    """(N, 6) |e_i| / ref_i of poses eta (N, 6) against set points eta_d ((6,) or (N, 6)),
    by the controller's own definition (angles wrapped, default references)."""
    eta = np.ascontiguousarray(eta, dtype=float).reshape(-1, 6)
    eta_d = np.ascontiguousarray(np.broadcast_to(np.asarray(eta_d, dtype=float), eta.shape))
    return _core.dimensionless_errors(eta, eta_d, _reference_controller())


@functools.lru_cache(maxsize=1)
def _reference_controller():
    """The default references (0.1 m, 10 deg), as every controller of the defaults has them."""
    return _core.SwitchingController(_core.ControllerParams(), _core.VehicleParams())


def core_metrics(t, dimless, switches: int = 0, diverged: bool = False):
    """The core's SimulationMetrics of ticks at times t (N,) with errors dimless (N, 6)."""
    t = np.ascontiguousarray(t, dtype=float).reshape(-1)
    dimless = np.ascontiguousarray(dimless, dtype=float).reshape(-1, 6)
    return _core.run_metrics(t, dimless, int(switches), len(t) if diverged else -1, CONVERGENCE_WINDOW,
                             ALLOWABLE_DIMLESS)


def as_dict(metrics, diverged_at: float | None = None) -> dict:
    """A core SimulationMetrics as the dict every tool reports (METRIC_KEYS)."""
    return {"converged": bool(metrics.converged), "final_max_dimless": float(metrics.final_max_dimless),
            "mean_error_norm": float(metrics.mean_error_norm), "switches": int(metrics.switches),
            "diverged": diverged_at is not None, "diverged_at": diverged_at}


def run_metrics(t, dimless, switches: int = 0, diverged_at: float | None = None) -> dict:
    """The metrics (METRIC_KEYS) of ticks at times t (N,) s with dimensionless errors
    dimless (N, 6): the core's implementation, the one tturt.simulate runs."""
    return as_dict(core_metrics(t, dimless, switches, diverged_at is not None), diverged_at)


def run_window(utimes: Sequence[int], start_utime: int, duration: float | None = None,
               end_utime: int | None = None) -> np.ndarray:
    """The mask of the states of the run: utime >= start_utime and, with a duration (s),
    utime < start_utime + duration (to the microsecond, so that a lockstep run's last tick
    at duration - period is in and the one at duration is not), and with end_utime,
    utime <= end_utime."""
    utimes = np.asarray(utimes, dtype=np.int64).reshape(-1)
    mask = utimes >= int(start_utime)
    if duration is not None:
        mask &= utimes < int(start_utime) + round(float(duration) * 1e6)
    if end_utime is not None:
        mask &= utimes <= int(end_utime)
    return mask


def state_metrics(utimes, eta, eta_d, start_utime: int, switches: int = 0, duration: float | None = None,
                  end_utime: int | None = None, diverged_at: float | None = None) -> dict:
    """The metrics of states heard over LCM (their utimes (N,) us and poses (N, 6))
    against the set point eta_d ((6,) or (N, 6)): the run's window (run_window), then
    run_metrics. What the SIL's report and an LCM log both compute."""
    utimes = np.asarray(utimes, dtype=np.int64).reshape(-1)
    eta = np.asarray(eta, dtype=float).reshape(-1, 6)
    mask = run_window(utimes, start_utime, duration, end_utime)
    eta_d = np.asarray(eta_d, dtype=float)
    targets = eta_d[mask] if eta_d.ndim == 2 else eta_d
    t = (utimes[mask] - int(start_utime)) * 1e-6
    return {**run_metrics(t, dimensionless_errors(eta[mask], targets), switches, diverged_at),
            "states": int(np.count_nonzero(mask))}


__all__ = ["ALLOWABLE_DIMLESS", "CONVERGENCE_WINDOW", "METRIC_KEYS", "as_dict", "core_metrics",
           "dimensionless_errors", "run_metrics", "run_window", "state_metrics"]


def steady_offsets(t, eta, eta_d, window: float = CONVERGENCE_WINDOW) -> np.ndarray:
    """(6,) |mean of e_i| over the ticks in the last `window` s (t (N,) s, poses eta (N, 6)
    against the set point eta_d (6,)): the steady-state offset per DOF, m and rad (angle
    errors wrapped). NaN with no ticks."""
    t = np.asarray(t, dtype=float).reshape(-1)
    eta = np.asarray(eta, dtype=float).reshape(-1, 6)
    if len(t) == 0:
        return np.full(6, np.nan)
    e = np.asarray(eta_d, dtype=float).reshape(6) - eta[t >= t[-1] - window + 1e-12]
    e[:, 3:] = np.angle(np.exp(1j * e[:, 3:]))
    return np.abs(e.mean(axis=0))
