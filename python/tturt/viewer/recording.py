"""A run as a rerun recording: the vehicle in 3D in the NED world frame and its time
series, on one timeline `time` (s).

Entities (world/ is the NED frame: x north, y east, z down):

- `world/vehicle`: the pose (a Transform3D per 3D frame); `world/vehicle/hull` a box of the
  thruster rows' length and width; `world/vehicle/thrusters` the four thrusters at their
  places; `world/vehicle/thrust` one arrow per thruster along its force at the measured
  servo angle, 0.3 m at the thrust limit;
- `world/setpoint` the set point as a ghost box, `world/allowable` the allowable box
  (+-ref in position) around it, `world/current` the current as an arrow, `world/path`
  the path's trail;
- time series (every recorded tick): `errors/<dof>` (|e_i| / ref_i) and `errors/band` (1),
  `thrust/f1..f4` and `thrust/limit`, `tilt/alpha_deg`, `tilt/configuration` (0
  horizontal, 1 vertical), `tilt/tilting`;
- the predictive policy's evaluations: `world/rollouts`, its two rollouts as line strips
  at each evaluation ("switch now" orange, "stay" blue, the branch taken wider), and
  `rollouts/cost_switch_now`, `rollouts/cost_stay`; for a log or a live daemon, those the
  controller published (debug.publish_rollouts);
- a log's or a live daemon's `status/mode` and `status/faults` (controller_status_t).

The 3D is decimated to at most `rate_3d` frames a second (50 Hz by default); the time
series keep every recorded tick.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .._ext import _core

NAMES = ("x", "y", "z", "roll", "pitch", "yaw")
#: m: an arrow's length at the thrust limit (or at the run's largest thrust without one).
ARROW_AT_LIMIT = 0.3
#: Hz: the 3D frames' rate at most.
RATE_3D = 50.0


def quaternions_xyzw(eta: np.ndarray) -> np.ndarray:
    """(N, 4) unit quaternions [x, y, z, w] of the ZYX Euler angles eta[:, 3:6] (body -> NED)."""
    phi, theta, psi = (0.5 * eta[:, k] for k in (3, 4, 5))
    cr, sr, cp, sp, cy, sy = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.stack([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy], axis=1)


def thruster_geometry(width: float, length: float) -> tuple[np.ndarray, callable]:
    """(4, 3) thruster positions in the body frame, and direction(alpha) -> (4, 3) unit
    force directions: read from the core's B(alpha) (its force rows; its moment rows give
    the places, r x d = m at two angles)."""
    b0, b1 = (np.asarray(_core.thrust_matrix(a, width, length)) for a in (0.0, math.pi / 2))
    places = []
    for j in range(4):
        rows, rhs = [], []
        for b in (b0, b1):
            d = b[:3, j]
            # r x d = m  <=>  -[d]x r = m
            rows.append(-np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]]))
            rhs.append(b[3:, j])
        places.append(np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0])

    def direction(alpha: float) -> np.ndarray:
        forces = np.asarray(_core.thrust_matrix(float(alpha), width, length))[:3].T
        return forces / np.linalg.norm(forces, axis=1, keepdims=True)

    return np.array(places), direction


def decimated(t: np.ndarray, rate: float) -> np.ndarray:
    """Indices of `t` at most `rate` a second apart (the first and the last kept)."""
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    step = 1.0 / rate
    keep = np.flatnonzero(np.diff(np.floor((t - t[0]) / step + 1e-9), prepend=-1.0) > 0)
    return np.unique(np.append(keep, len(t) - 1))


def predictive_evaluations(result) -> list[dict]:
    """The predictive policy's evaluations of a run, each with its two rollouts: the run's
    controller stepped again through the recorded states (exactly what it saw in a run
    without sensor noise, every tick recorded), and at each tick an evaluation starts, the
    core's rollouts from the state before that tick (SwitchingController.rollouts).
    [{t, tick, switch_now (K, 6), stay (K, 6), switch_now_cost, stay_cost, switched}]; []
    for another policy, a run without a spec, with sensor noise or not every tick recorded."""
    spec = getattr(result, "spec", None)
    if spec is None:
        return []
    scenario = spec.scenario_of()
    c = scenario.controller
    noise = scenario.simulation.noise
    dt = c.control_period
    ticks = len(result.t)
    if (c.policy.kind != _core.SwitchingPolicy.PREDICTIVE or c.continuous_tilt or np.any(noise.eta_std)
            or np.any(noise.nu_std) or ticks < 2 or abs((result.t[1] - result.t[0]) - dt) > 1e-9):
        return []
    controller = _core.SwitchingController(c, scenario.vehicle)
    state = _core.ControllerState()
    eta_d = np.asarray(scenario.eta_d, dtype=float)
    out, pending = [], None
    for k in range(ticks):
        eta, nu = result.eta[k], result.nu[k]
        before = _core.ControllerState(state)
        done = state.evaluations
        controller.step(state, k, eta, nu, eta_d, float(result.alpha[k]))
        if not before.evaluating and (state.evaluating or state.evaluations > done):
            paths = controller.rollouts(before, k, eta, nu, eta_d)
            pending = {"t": float(result.t[k]), "tick": k, **paths}
        if pending is not None and state.evaluations > done:  # it ended: did the run switch?
            pending["switched"] = state.switches > before.switches
            out.append(pending)
            pending = None
    return out


def log_rollouts(rr: Any, evaluations: list[dict]) -> None:
    """Each evaluation's two rollouts as 3D line strips at its time: "switch now" orange,
    "stay" blue, the one the controller took drawn wider; cleared at the next."""
    for e in evaluations:
        rr.set_time("time", duration=e["t"])
        took_switch = e["switched"]
        rr.log("world/rollouts", rr.LineStrips3D(
            [e["switch_now"][:, :3], e["stay"][:, :3]],
            colors=[(255, 140, 0), (60, 120, 255)],
            radii=[0.012 if took_switch else 0.004, 0.004 if took_switch else 0.012],
            labels=[f"switch now: {e['switch_now_cost']:.0f}", f"stay: {e['stay_cost']:.0f}"]))
        rr.log("rollouts/cost_switch_now", rr.Scalars(e["switch_now_cost"]))
        rr.log("rollouts/cost_stay", rr.Scalars(e["stay_cost"]))


def log_replay(rr: Any, replayed) -> int:
    """A `tturt replay` of a log (tturt.vehicle.replay.ReplayResult) on the same timeline:
    `replay/f1..f4` the replayed commands, `replay/difference` the largest |difference| of
    each tick from the logged one (N or rad) and `replay/mismatch` (1 where they differ
    beyond the tolerance, or in configuration, tilting or the state used). Returns the ticks."""
    keep = ~np.asarray(replayed.stop, dtype=bool)
    if not keep.any():
        return 0
    time = rr.TimeColumn("time", duration=np.asarray(replayed.t, dtype=float)[keep])
    thrust = np.asarray(replayed.replayed["thrust"], dtype=float)[keep]
    for j in range(4):
        rr.send_columns(f"replay/f{j + 1}", indexes=[time], columns=rr.Scalars.columns(scalars=thrust[:, j]))
    rr.send_columns("replay/difference", indexes=[time],
                    columns=rr.Scalars.columns(scalars=np.asarray(replayed.difference, dtype=float)[keep]))
    rr.send_columns("replay/mismatch", indexes=[time],
                    columns=rr.Scalars.columns(scalars=np.asarray(replayed.mismatch, dtype=float)[keep]))
    return int(keep.sum())


def _settings(result) -> dict:
    """The run's vehicle, references, thrust limit, set point and current (the defaults
    for a run without a spec, e.g. read back from a log)."""
    out = {"vehicle": _core.VehicleParams(), "references": np.array([0.1] * 3 + [math.radians(10.0)] * 3),
           "max_thrust": math.inf, "eta_d": None, "current": np.zeros(3)}
    spec = getattr(result, "spec", None)
    if spec is not None:
        scenario = spec.scenario_of()
        c = scenario.controller
        out.update(vehicle=scenario.vehicle, max_thrust=float(c.max_thrust), eta_d=np.asarray(scenario.eta_d),
                   references=np.array([c.position_reference] * 3 + [c.angle_reference] * 3),
                   current=np.asarray(scenario.plant.disturbance.current_ned))
    return out


def hull_half_sizes(vehicle) -> list[float]:
    """Half sizes of the hull's box: the thruster rows' length and width, 0.6 W high."""
    return [vehicle.length / 2, vehicle.width / 2, 0.3 * vehicle.width]


def log_vehicle(rr: Any, vehicle, places: np.ndarray) -> None:
    """The NED world and the vehicle's static parts: hull box and thrusters (static)."""
    rr.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)  # NED: x north, y east, z down
    rr.log("world/vehicle/hull", rr.Boxes3D(half_sizes=[hull_half_sizes(vehicle)], colors=[(90, 140, 200)]),
           static=True)
    rr.log("world/vehicle/thrusters", rr.Points3D(places, radii=0.03, colors=[(240, 160, 40)],
                                                   labels=[f"T{j + 1}" for j in range(4)]), static=True)


def log_setpoint(rr: Any, eta_d: np.ndarray, position_reference: float) -> None:
    """The set point's pose and the allowable box (+-ref in position) around it (static)."""
    rr.log("world/setpoint", rr.Transform3D(translation=eta_d[:3], quaternion=quaternions_xyzw(eta_d[None, :])[0]),
           static=True)
    rr.log("world/allowable", rr.Boxes3D(centers=[eta_d[:3]], half_sizes=[[position_reference] * 3],
                                         colors=[(80, 200, 120, 40)]), static=True)


#: The time-series views of the layout: (name, the entities they plot), as log_run names them.
SERIES_VIEWS = (("errors / reference", ("errors/**",)), ("thrust, N", ("thrust/**",)),
                ("tilt angle, deg", ("tilt/alpha_deg",)), ("configuration, tilting", ("tilt/configuration",
                                                                                       "tilt/tilting")))
#: And the live view's (viewer/live.py): the pose heard, the controller's mode and faults.
STATUS_VIEWS = (("mode, faults", ("status/**",)),)
LIVE_SERIES_VIEWS = (("pose, m and deg", ("pose/**",)),) + STATUS_VIEWS


def blueprint(replay: bool = False, rollouts: bool = False, live: bool = False, status: bool = False):
    """The viewer's layout: the 3D world large on the left, one time-series view per group on
    the right (rerun's own layout showed only some of the series). live: also the pose heard,
    the mode and faults, and the rollout costs; status: the mode and faults (a log's)."""
    import rerun.blueprint as rrb

    views = SERIES_VIEWS + (LIVE_SERIES_VIEWS if live else STATUS_VIEWS if status else ())
    rollouts = rollouts or live
    series = [rrb.TimeSeriesView(name=name, origin="/", contents=list(contents)) for name, contents in views]
    if replay:
        series.append(rrb.TimeSeriesView(name="replayed against logged", origin="replay"))
    if rollouts:
        series.append(rrb.TimeSeriesView(name="rollout costs", origin="rollouts"))
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial3DView(name="vehicle (NED)", origin="world"), rrb.Vertical(*series),
                                        column_shares=[3, 2]))


def log_status(rr: Any, status: dict) -> int:
    """The controller's mode and faults ({t, mode, faults}: a log's, RunLog.status_series)
    as `status/mode` and `status/faults`, the live view's entities. Returns the samples."""
    time = rr.TimeColumn("time", duration=np.asarray(status["t"], dtype=float))
    for name in ("mode", "faults"):
        rr.send_columns(f"status/{name}", indexes=[time],
                        columns=rr.Scalars.columns(scalars=np.asarray(status[name], dtype=float)))
    return len(status["t"])


def log_run(rr: Any, result, *, eta_d=None, rate_3d: float = RATE_3D, static_context: bool = True,
            evaluations: list[dict] | None = None, status: dict | None = None) -> dict:
    """Logs `result` to the current rerun recording; returns what was logged (counts).
    evaluations: the predictive evaluations to show (default: predictive_evaluations(result));
    status: the controller's mode and faults (log_status), a log's."""
    s = _settings(result)
    eta_d = s["eta_d"] if eta_d is None else np.asarray(eta_d, dtype=float)
    t = np.asarray(result.t, dtype=float)
    eta = np.asarray(result.eta, dtype=float)
    vehicle = s["vehicle"]
    places, direction = thruster_geometry(vehicle.width, vehicle.length)
    every = decimated(t, rate_3d)
    time = rr.TimeColumn("time", duration=t[every])

    # --- the world and the vehicle's static parts -----------------------------------
    log_vehicle(rr, vehicle, places)
    if eta_d is not None and static_context:
        log_setpoint(rr, eta_d, float(s["references"][0]))
        rr.log("world/setpoint/ghost", rr.Boxes3D(half_sizes=[hull_half_sizes(vehicle)], colors=[(200, 200, 200, 60)]),
               static=True)
    if np.any(s["current"]) and static_context:
        rr.log("world/current", rr.Arrows3D(origins=[eta[0, :3] - [0, 0, 0.5]], vectors=[s["current"]],
                                            colors=[(60, 170, 255)], labels=["current (m/s)"]), static=True)
    if len(t) and static_context:
        rr.log("world/path", rr.LineStrips3D([eta[every, :3]], colors=[(150, 150, 150)]), static=True)

    # --- the vehicle over time (3D frames) -------------------------------------------
    rr.send_columns("world/vehicle", indexes=[time],
                    columns=rr.Transform3D.columns(translation=eta[every, :3], quaternion=quaternions_xyzw(eta[every])))
    scale = ARROW_AT_LIMIT / (s["max_thrust"] if math.isfinite(s["max_thrust"])
                              else max(1e-9, float(np.max(np.abs(result.thrust))) if len(t) else 1.0))
    thrust = np.asarray(result.thrust, dtype=float)
    alpha = np.asarray(result.alpha, dtype=float)
    vectors = np.concatenate([direction(alpha[i]) * (thrust[i, :, None] * scale) for i in every]) if len(every) \
        else np.zeros((0, 3))
    origins = np.tile(places, (len(every), 1))
    rr.send_columns("world/vehicle/thrust", indexes=[time],
                    columns=rr.Arrows3D.columns(origins=origins, vectors=vectors).partition([4] * len(every)))

    # --- time series, every recorded tick ----------------------------------------------
    full = rr.TimeColumn("time", duration=t)
    d = np.asarray(result.dimless, dtype=float)
    for i, name in enumerate(NAMES):
        rr.send_columns(f"errors/{name}", indexes=[full], columns=rr.Scalars.columns(scalars=d[:, i]))
    rr.send_columns("errors/band", indexes=[full], columns=rr.Scalars.columns(scalars=np.ones(len(t))))
    for j in range(4):
        rr.send_columns(f"thrust/f{j + 1}", indexes=[full], columns=rr.Scalars.columns(scalars=thrust[:, j]))
    if math.isfinite(s["max_thrust"]):
        rr.send_columns("thrust/limit", indexes=[full],
                        columns=rr.Scalars.columns(scalars=np.full(len(t), s["max_thrust"])))
    rr.send_columns("tilt/alpha_deg", indexes=[full], columns=rr.Scalars.columns(scalars=np.degrees(alpha)))
    rr.send_columns("tilt/configuration", indexes=[full],
                    columns=rr.Scalars.columns(scalars=np.asarray(result.configuration, dtype=float)))
    rr.send_columns("tilt/tilting", indexes=[full],
                    columns=rr.Scalars.columns(scalars=np.asarray(result.tilting, dtype=float)))
    evaluations = predictive_evaluations(result) if evaluations is None else evaluations
    log_rollouts(rr, evaluations)
    counts = {"frames_3d": int(len(every)), "ticks": int(len(t)), "evaluations": len(evaluations)}
    if status is not None:
        counts["status"] = log_status(rr, status)
    return counts


def save(result, path: str | Path, *, name: str = "tturt", eta_d=None, rate_3d: float = RATE_3D,
         replayed=None, evaluations: list[dict] | None = None, status: dict | None = None) -> dict:
    """Writes `result` (and a replay of it, if given) as a rerun recording to `path` (.rrd),
    without a viewer. evaluations, status: as log_run takes them."""
    import rerun as rr

    stream = rr.RecordingStream("tturt", recording_id=None)
    stream.send_recording_name(name) if hasattr(stream, "send_recording_name") else None
    stream.save(str(path))
    with stream:
        counts = log_run(rr, result, eta_d=eta_d, rate_3d=rate_3d, evaluations=evaluations, status=status)
        if replayed is not None:
            counts["replayed_ticks"] = log_replay(rr, replayed)
        stream.send_blueprint(blueprint(replay=replayed is not None, rollouts=counts["evaluations"] > 0,
                                        status=status is not None))
    stream.flush()
    stream.disconnect()
    return counts
