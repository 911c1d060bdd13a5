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
   - ``switches``: configuration changes (tilts started), counted by whoever recorded them;
   - ``steady_offset``: ``|mean_k e_k,i|`` over the ticks of the window, per DOF, m and rad
     (e = eta_d - eta, angles wrapped): the steady-state offset; None after a divergence
     or where only the errors' magnitudes are known.

docs/logs.md has the definitions and what each recorder counts.
"""
from __future__ import annotations

import functools
from typing import Sequence

import numpy as np

from .._ext import _core

#: A run has converged when every dimensionless error stays below this ...
ALLOWABLE_DIMLESS = 1.0
#: ... over the last this many seconds of the run (or the whole run if shorter).
CONVERGENCE_WINDOW = 10.0
#: The keys of a metrics dict, in order.
METRIC_KEYS = ("converged", "final_max_dimless", "mean_error_norm", "switches", "diverged", "diverged_at",
               "steady_offset")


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


def tracking_errors(eta, eta_d) -> np.ndarray:
    """(N, 6) e = eta_d - eta of poses eta (N, 6) against set points eta_d ((6,) or (N, 6)),
    m and rad, angles wrapped: the controller's own definition."""
    eta = np.ascontiguousarray(eta, dtype=float).reshape(-1, 6)
    eta_d = np.ascontiguousarray(np.broadcast_to(np.asarray(eta_d, dtype=float), eta.shape))
    return _core.tracking_errors(eta, eta_d)


def core_metrics(t, dimless, switches: int = 0, diverged: bool = False, errors=None):
    """The core's SimulationMetrics of ticks at times t (N,) with errors dimless (N, 6)
    and, if given, their signed errors (N, 6; m, rad: the steady offset)."""
    t = np.ascontiguousarray(t, dtype=float).reshape(-1)
    dimless = np.ascontiguousarray(dimless, dtype=float).reshape(-1, 6)
    errors = np.zeros((0, 6)) if errors is None else np.ascontiguousarray(errors, dtype=float).reshape(-1, 6)
    return _core.run_metrics(t, dimless, int(switches), len(t) if diverged else -1, CONVERGENCE_WINDOW,
                             ALLOWABLE_DIMLESS, errors)


def as_dict(metrics, diverged_at: float | None = None) -> dict:
    """A core SimulationMetrics as the dict every tool reports (METRIC_KEYS)."""
    offset = np.asarray(metrics.steady_offset, dtype=float)
    return {"converged": bool(metrics.converged), "final_max_dimless": float(metrics.final_max_dimless),
            "mean_error_norm": float(metrics.mean_error_norm), "switches": int(metrics.switches),
            "diverged": diverged_at is not None, "diverged_at": diverged_at,
            "steady_offset": [float(v) for v in offset] if np.all(np.isfinite(offset)) else None}


def run_metrics(t, dimless, switches: int = 0, diverged_at: float | None = None, errors=None) -> dict:
    """The metrics (METRIC_KEYS) of ticks at times t (N,) s with dimensionless errors
    dimless (N, 6) and, for the steady offset, their signed errors (N, 6; m, rad): the
    core's implementation, the one tturt.simulate runs."""
    return as_dict(core_metrics(t, dimless, switches, diverged_at is not None, errors), diverged_at)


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
    return {**run_metrics(t, dimensionless_errors(eta[mask], targets), switches, diverged_at,
                          tracking_errors(eta[mask], targets)),
            "states": int(np.count_nonzero(mask))}


__all__ = ["ALLOWABLE_DIMLESS", "CONVERGENCE_WINDOW", "METRIC_KEYS", "as_dict", "core_metrics",
           "dimensionless_errors", "run_metrics", "run_window", "state_metrics", "tracking_errors"]
