"""Replaying an LCM log through the controller: `tturt replay LOG`.

The log's states, set points and foreign thrust commands are fed to a fresh
`tturt._node.ControllerNode` (tturt-controller's own logic) at the logged tick times,
with no clock (as fast as it computes), and each command it returns is compared with the
one the daemon sent. With the configuration that recorded the log, the two are equal;
with another one, the replay shows what that configuration would have commanded given
the same states (open loop: the vehicle would have moved otherwise).

The tick times (docs/logs.md):

- **lockstep** (`tturt sil --lockstep`): tturt-controller ticks once per state, at the
  state's utime (the simulated time), with the set points received before. The log holds
  everything that decides a tick, so the replay is exact.
- **fixed rate**: tturt-controller ticks on its own clock; each command carries the tick's
  time (utime) and the utime of the state it was computed from (state_utime). The replay
  ticks at those times and, before each active tick, gives the controller exactly the
  states up to the one in force; the set point it waited for comes just before its first
  active tick. When the other messages reached the controller is not logged (set points
  after the first, states before an inactive tick, another controller's commands): they
  are given at their arrival at the logger, mapped onto the controller's clock (the
  smallest state delay taken as zero). A tick whose inputs arrived within that
  uncertainty of it may differ.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._ext import _node
from .lcmlog import RunLog, VerifiedEvents, decode, read_log

#: A replayed command equals the logged one when no thrust (N) or tilt command (rad)
#: differs by more than this (and configuration, tilting and state_utime are the same).
DEFAULT_TOLERANCE = 1e-9


@dataclass
class ReplayResult:
    """One row per logged tick (and the final stop command, if logged): the logged and
    the replayed commands side by side."""

    path: str
    mode: str  #: "lockstep" or "fixed-rate"
    config_source: str  #: where the configuration came from
    utime: np.ndarray  #: (N,) the ticks' times, us (the controller's clock)
    t: np.ndarray  #: (N,) s from the run's start (or the first tick)
    logged: dict  #: thrust (N, 4), alpha_command, configuration, tilting, state_utime
    replayed: dict
    stop: np.ndarray  #: (N,) True for the stop command's row
    tolerance: float = DEFAULT_TOLERANCE
    notes: list = field(default_factory=list)

    @property
    def difference(self) -> np.ndarray:
        """(N,) the largest |thrust| (N) or |alpha_command| (rad) difference of each tick."""
        if len(self.utime) == 0:
            return np.zeros(0)
        thrust = np.abs(self.replayed["thrust"] - self.logged["thrust"]).max(axis=1)
        return np.maximum(thrust, np.abs(self.replayed["alpha_command"] - self.logged["alpha_command"]))

    @property
    def mismatch(self) -> np.ndarray:
        """(N,) True where the commands differ: beyond the tolerance, or in configuration,
        tilting or the state they were computed from."""
        discrete = np.zeros(len(self.utime), bool)
        for name in ("configuration", "tilting", "state_utime"):
            discrete |= self.replayed[name] != self.logged[name]
        return discrete | (self.difference > self.tolerance)

    def summary(self) -> dict:
        difference, mismatch = self.difference, self.mismatch
        first = int(np.argmax(mismatch)) if mismatch.any() else None
        largest = int(np.argmax(difference)) if len(difference) else None
        return {
            "log": self.path,
            "mode": self.mode,
            "controller_config": self.config_source,
            "ticks": int(np.count_nonzero(~self.stop)),
            "largest_difference": float(difference.max()) if len(difference) else 0.0,
            "largest_difference_at": None if largest is None else self._where(largest),
            "differing_ticks": int(np.count_nonzero(mismatch)),
            "first_difference": None if first is None else {**self._where(first), **self._row(first)},
            "configuration_differs": int(np.count_nonzero(self.replayed["configuration"] != self.logged["configuration"])),
            "tilting_differs": int(np.count_nonzero(self.replayed["tilting"] != self.logged["tilting"])),
            "tolerance": self.tolerance,
            "same": not mismatch.any(),
            "notes": list(self.notes),
        }

    def _where(self, i: int) -> dict:
        return {"tick": i, "t": float(self.t[i]), "utime": int(self.utime[i]), "stop_command": bool(self.stop[i])}

    def _row(self, i: int) -> dict:
        def values(side):
            return {"thrust": side["thrust"][i].tolist(), "alpha_command": float(side["alpha_command"][i]),
                    "configuration": int(side["configuration"][i]), "tilting": bool(side["tilting"][i]),
                    "state_utime": int(side["state_utime"][i])}

        return {"logged": values(self.logged), "replayed": values(self.replayed)}

    def columns(self) -> dict:
        """The per-tick table (for CSV): name -> (N,) or (N, k) array."""
        return {"tick": np.arange(len(self.utime)), "utime": self.utime, "t": self.t, "stop_command": self.stop,
                **{f"logged_{k}": v for k, v in self.logged.items()},
                **{f"replayed_{k}": v for k, v in self.replayed.items()},
                "difference": self.difference, "differs": self.mismatch}


def load_config(source=None, log: RunLog | None = None):
    """The controller configuration to replay with, and where it came from: a file (YAML,
    tturt-controller --config's), or None for the one the log recorded (tturt sil logs)."""
    if source is not None:
        path = Path(source)
        if not path.is_file():
            raise ValueError(f"--controller-config {source}: no such file")
        return _node.load_controller_config(str(path)), str(path)
    text = (log.run_info or {}).get("controller_config") if log is not None else None
    if not text:
        raise ValueError(f"{log.path if log else 'the log'} does not record its controller's configuration "
                         "(logs of tturt sil --log do): give --controller-config FILE")
    return _node.parse_controller_config(text, "the log's controller configuration"), "recorded in the log"


def _mode_of(log: RunLog, own: np.ndarray) -> str:
    info = log.run_info or {}
    if "lockstep" in info:
        return "lockstep" if info["lockstep"] else "fixed-rate"
    active = own & (log.thrust_state_utime > 0) & (log.thrust_valid_us > 0)
    if active.any() and np.all(log.thrust_utime[active] == log.thrust_state_utime[active]):
        return "lockstep"  # every tick at the utime of its state: tturt-controller --lockstep
    return "fixed-rate"


def _command(data: bytes) -> tuple:
    from .. import msgs

    m = msgs.thrust_command_t.decode(data)
    return m.thrust, m.alpha_command, m.configuration, bool(m.tilting), m.state_utime


def replay(path, controller_config=None, tolerance: float = DEFAULT_TOLERANCE, key_file=None) -> ReplayResult:
    """Replays the log at `path` through tturt-controller's logic (see the module's
    docstring); controller_config: a configuration file, or None for the log's own.
    key_file: a signed log's key: only the messages the daemons could accept are replayed
    (without it a signed log's forgeries reach the replayed controller too, with a warning).
    ValueError (one line) for a missing file, a file that is not a log, an empty log, a
    log without states or commands."""
    log = read_log(path, key_file=key_file)
    config, config_source = load_config(controller_config, log)
    channels = dict(config.channels)
    if {k: log.channels[k] for k in channels} != channels:  # the controller listened elsewhere
        log = read_log(path, channels, key_file=key_file)
    source = log.controller_source()
    if source is None or len(log.state_t) == 0:
        raise ValueError(f"{path}: the log holds no {'thrust commands' if source is None else 'states'} "
                         f"on {channels['thrust'] if source is None else channels['state']}: nothing to replay")
    mode = _mode_of(log, log.own_commands())
    node = _node.ControllerNode(config, source)  # its own commands, heard back, are ignored as the daemon's are
    info = log.run_info or {}
    if info.get("plant_source"):  # the recording controller took only its plant's states
        node.pair_with_plant(int(info["plant_source"]))
    # As the recording controller checked the states' digests; a what-if never does: the
    # states name the recorded plant's vehicle and servo, which another configuration may
    # differ from on purpose (a slower servo).
    node.check_digests(controller_config is None and bool(info.get("digest_check", True)))
    states, others, sequence, logged = _logged_events(path, channels, source, key_file)
    if not logged:
        raise ValueError(f"{path}: no thrust command of the recording controller: nothing to compare")

    deliver = {channels["state"]: node.on_state_packet, channels["setpoint"]: node.on_setpoint_packet,
               channels["thrust"]: node.on_thrust_packet}
    replayed: dict[int, list] = {}  # utime -> the replayed tick commands at that time
    if mode == "lockstep":
        _replay_lockstep(node, states, others, sequence, deliver, replayed)
    else:
        _replay_fixed_rate(node, states, others, logged, deliver, channels, replayed)
    rows_logged, rows_replayed, utimes, stops, notes = _paired(node, logged, replayed)
    ticks = [s.ticks for s in log.status]
    logged_ticks = sum(1 for _, stop, _ in logged if not stop)
    if ticks and max(ticks) > logged_ticks:
        notes.append(f"the controller reported {max(ticks)} ticks, the log holds {logged_ticks} of their commands: "
                     "the replay's tick count (and so its tilt timing) may differ")
    utime = np.array(utimes, np.int64)
    try:
        start = log.run_bounds()["start_utime"]
    except ValueError:
        start = int(utime[0]) if len(utime) else 0
    return ReplayResult(path=str(path), mode=mode, config_source=config_source, utime=utime,
                        t=(utime - start) * 1e-6, logged=_side(rows_logged), replayed=_side(rows_replayed),
                        stop=np.array(stops, bool), tolerance=float(tolerance), notes=notes)


def _logged_events(path, channels: dict, source: int, key_file=None) -> tuple[list, list, list, list]:
    """The logged events the controller hears, in the log's order, stripped of
    signatures (with key_file: only those it could accept, as read_log takes them):
    states (logger stamp, utime, data), the others (stamp, channel, data), their sequence
    ((0, state index) or (1, other index)), and the recording controller's commands
    (utime, stop, command tuple)."""
    from .. import msgs

    states, others, sequence, logged = [], [], [], []
    kinds = {channels["state"]: msgs.vehicle_state_t, channels["setpoint"]: msgs.setpoint_t,
             channels["thrust"]: msgs.thrust_command_t}
    for stamp, channel, data in VerifiedEvents(path, key_file, kinds):
        kind = kinds.get(channel)
        if kind is None:
            continue
        try:
            message, data = decode(kind, data)
        except ValueError:
            message = None  # garbage reaches the controller, which counts it
        if channel == channels["state"]:
            sequence.append((0, len(states)))
            states.append((stamp, None if message is None else message.utime, data))
        elif channel == channels["thrust"] and message is not None and message.source == source:
            logged.append((message.utime, message.valid_us == 0, _command(data)))
        else:
            sequence.append((1, len(others)))
            others.append((stamp, channel, data))
    return states, others, sequence, logged


def _paired(node, logged: list, replayed: dict) -> tuple[list, list, list, list, list]:
    """Each logged command beside the replayed one of its tick (by utime, in order; a
    stop command beside the node's own stop command): the two rows, their utimes and
    stop flags, and notes on commands without a partner."""
    rows_logged, rows_replayed, utimes, stops, notes = [], [], [], [], []
    used: dict[int, int] = {}
    missing = 0
    for utime, stop, command in logged:
        if stop:
            mine = _command(node.stop_command(utime))
        else:
            k = used.get(utime, 0)
            candidates = replayed.get(utime, [])
            if k >= len(candidates):
                missing += 1
                continue
            used[utime] = k + 1
            mine = candidates[k]
        rows_logged.append(command)
        rows_replayed.append(mine)
        utimes.append(utime)
        stops.append(stop)
    extra = sum(len(v) for v in replayed.values()) - sum(used.values())
    if missing:
        notes.append(f"{missing} logged commands have no replayed tick (a state missing from the log?)")
    if extra:
        notes.append(f"{extra} replayed ticks have no logged command (commands missing from the log?)")
    return rows_logged, rows_replayed, utimes, stops, notes


def _side(rows: list) -> dict:
    """Command tuples as the arrays of ReplayResult.logged / .replayed."""
    if not rows:
        return {"thrust": np.zeros((0, 4)), "alpha_command": np.zeros(0), "configuration": np.zeros(0, np.int8),
                "tilting": np.zeros(0, bool), "state_utime": np.zeros(0, np.int64)}
    thrust, alpha, configuration, tilting, state_utime = zip(*rows)
    return {"thrust": np.array(thrust, float).reshape(-1, 4), "alpha_command": np.array(alpha, float),
            "configuration": np.array(configuration, np.int8), "tilting": np.array(tilting, bool),
            "state_utime": np.array(state_utime, np.int64)}


def _replay_lockstep(node, states, others, sequence, deliver, replayed) -> None:
    """tturt-controller --lockstep: a state with a new utime is a tick at that utime;
    everything else is heard, in the log's order, at the time of the last tick (0 before
    the first)."""
    now = -1
    for which, i in sequence:
        if which == 1:
            _, channel, data = others[i]
            deliver[channel](data, max(now, 0))
            continue
        _, utime, data = states[i]
        if utime is None or utime <= now:
            node.on_state_packet(data, max(now, 0))  # counted, no tick
            continue
        foreign = node.foreign_states
        node.on_state_packet(data, utime)
        if node.foreign_states > foreign:  # not the paired plant's: the daemon ticks on none of them
            continue
        now = utime
        replayed.setdefault(now, []).append(_command(node.tick(now)))


def _replay_fixed_rate(node, states, others, logged, deliver, channels, replayed) -> None:
    """tturt-controller's fixed-rate loop: a tick at each logged command's utime; before an
    active one, the states up to the one it was computed from; other messages at their
    arrival at the logger, on the controller's clock."""
    stamped = [(stamp - utime) for stamp, utime, _ in states if utime is not None]
    offset = min(stamped) if stamped else 0  # logger clock - sender clock, the fastest state's delay taken as 0

    def arrival(stamp):
        return stamp - offset

    si = oi = 0
    controlled = False  # a logged tick computed from a state has been replayed
    for utime, stop, command in logged:
        if stop:
            continue
        state_utime = command[4]
        while si < len(states):
            stamp, s_utime, data = states[si]
            if state_utime > 0:  # active: exactly the states up to the one in force
                due = s_utime is not None and s_utime <= state_utime
            else:
                due = arrival(stamp) <= utime
            if not due:
                break
            now = min(utime, arrival(stamp) if s_utime is None else max(arrival(stamp), s_utime))
            node.on_state_packet(data, now)
            si += 1
        while oi < len(others):
            stamp, channel, data = others[oi]
            if channel == channels["setpoint"] and not controlled:
                # Until the controller first controls, a set point is what it waits for: the
                # first active tick is the first one after its arrival.
                due = state_utime > 0
            else:
                due = arrival(stamp) <= utime
            if not due:
                break
            deliver[channel](data, min(utime, max(arrival(stamp), 0)))
            oi += 1
        controlled = controlled or state_utime > 0
        replayed.setdefault(utime, []).append(_command(node.tick(utime)))


__all__ = ["DEFAULT_TOLERANCE", "ReplayResult", "load_config", "replay"]
