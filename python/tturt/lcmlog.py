"""Reading an LCM log of a TTURT run (lcm-logger output) into arrays."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _core
from .simulation import SimulationResult, dimensionless_errors

#: The default LCM channels, from the core's registry of names.
CHANNELS = dict(_core.NAMES["channels"])


@dataclass
class RunLog:
    """Decoded messages; times in s from the first state, on the logger's receive clock
    (one clock for every channel, whoever sent them)."""

    state_t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    alpha: np.ndarray
    thrust_t: np.ndarray
    thrust: np.ndarray
    configuration: np.ndarray
    tilting: np.ndarray
    setpoint_t: np.ndarray
    eta_d: np.ndarray  #: (K, 6) every set point received
    status: list = field(default_factory=list)  #: decoded controller_status_t
    counts: dict = field(default_factory=dict)  #: messages per channel
    undecodable: int = 0

    def as_result(self) -> SimulationResult:
        """On the state's time base (thrust held from its last command), dimensionless
        errors against the set point in force: the simulator's figures then apply."""
        if len(self.state_t) == 0 or len(self.setpoint_t) == 0:
            raise ValueError("the log holds no states or no set point")
        hold = np.searchsorted(self.thrust_t, self.state_t, side="right") - 1
        has_command = hold >= 0
        hold = np.clip(hold, 0, None)
        thrust = np.where(has_command[:, None], self.thrust[hold] if len(self.thrust) else 0.0, 0.0)
        configuration = np.where(has_command, self.configuration[hold] if len(self.thrust) else 0, 0)
        tilting = np.where(has_command, self.tilting[hold] if len(self.thrust) else False, False)
        sp = np.clip(np.searchsorted(self.setpoint_t, self.state_t, side="right") - 1, 0, None)
        dimless = dimensionless_errors(self.eta, self.eta_d[sp])
        switches = int(np.count_nonzero(np.diff(self.configuration.astype(int)))) if len(self.thrust) else 0
        return SimulationResult(t=self.state_t, eta=self.eta, nu=self.nu, alpha=self.alpha, thrust=thrust,
                                configuration=configuration.astype(np.int8), tilting=tilting.astype(bool),
                                dimless=dimless, switches=switches, diverged_at=None, rk4_steps=0,
                                options={"source": "lcm log"})


def read_log(path: str | Path, channels: dict | None = None) -> RunLog:
    """Decodes a log with tturt.msgs; raises ValueError if it is not an LCM log."""
    import lcm

    from . import msgs

    names = {**CHANNELS, **(channels or {})}
    decoders = {names["state"]: msgs.vehicle_state_t, names["setpoint"]: msgs.setpoint_t,
                names["thrust"]: msgs.thrust_command_t, names["status"]: msgs.controller_status_t}
    rows: dict[str, list] = {name: [] for name in decoders}
    counts: dict[str, int] = {}
    undecodable = 0
    try:
        log = lcm.EventLog(str(path), "r")
    except (IOError, OSError, ValueError) as exc:
        raise ValueError(f"cannot read LCM log {path}: {exc}") from exc
    try:
        for event in log:
            counts[event.channel] = counts.get(event.channel, 0) + 1
            decoder = decoders.get(event.channel)
            if decoder is None:
                continue
            try:
                rows[event.channel].append((event.timestamp, decoder.decode(event.data)))
            except ValueError:
                undecodable += 1
    except (IOError, OSError) as exc:
        raise ValueError(f"{path} is not a readable LCM log: {exc}") from exc
    finally:
        log.close()
    if not counts:
        raise ValueError(f"{path} holds no LCM events: not an lcm-logger file?")
    states, setpoints = rows[names["state"]], rows[names["setpoint"]]
    thrusts, statuses = rows[names["thrust"]], rows[names["status"]]
    t0 = states[0][0] if states else 0

    def times(messages):
        return np.array([(stamp - t0) * 1e-6 for stamp, _ in messages], dtype=float)

    def field_of(messages, name, width, dtype=float):
        values = np.array([getattr(m, name) for _, m in messages], dtype=dtype)
        return values.reshape(-1, width) if width > 1 else values

    return RunLog(
        state_t=times(states),
        eta=field_of(states, "eta", 6),
        nu=field_of(states, "nu", 6),
        alpha=field_of(states, "alpha", 1),
        thrust_t=times(thrusts),
        thrust=field_of(thrusts, "thrust", 4),
        configuration=field_of(thrusts, "configuration", 1, np.int8),
        tilting=field_of(thrusts, "tilting", 1, bool),
        setpoint_t=times(setpoints),
        eta_d=field_of(setpoints, "eta_d", 6),
        status=[m for _, m in statuses],
        counts=counts,
        undecodable=undecodable,
    )
