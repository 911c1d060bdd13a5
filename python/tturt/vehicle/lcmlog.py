"""Reading an LCM log of a TTURT run (lcm-logger output): arrays, the run's metrics, CSV.

A log holds every message heard, from before the set point was sent to after the
controller stopped. `RunLog.metrics()` and `RunLog.as_result()` take the run itself
(tturt.run.metrics.run_window): the states from the run's first set point for the run's
duration, timed by their utime, which is exactly what the SIL's report measures. Logs of
`tturt sil` say what the run was on RUN_CHANNEL (its start, duration, mode, the
controller's configuration and the scenario: see docs/logs.md); for other logs the run is
the states the controller answered while active.
"""
from __future__ import annotations

import functools
import json
import os
import re
import stat
import struct
import warnings
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np

from .._ext import _core, _node
from ..run import metrics as run_metrics
from ..files.export import csv_writer
from ..run.simulation import SimulationResult

#: The default LCM channels, from the core's registry of names.
CHANNELS = dict(_core.NAMES["channels"])
#: The channel on which tturt sil describes its run (a JSON document, not an LCM type),
#: published for lcm-logger at the start and the end of a logged run.
RUN_CHANNEL = "TTURT_SIL_RUN"
#: What RUN_CHANNEL's documents say they are.
RUN_KIND = "tturt sil run"
#: A signed message's trailer: "TSG1", a link id, a timestamp and an HMAC (signing.hpp).
SIGNATURE_MAGIC, SIGNATURE_BYTES = b"TSG1", 45


def _message_types() -> dict:
    from .. import msgs

    return {name: getattr(msgs, name) for name in ("vehicle_state_t", "setpoint_t", "thrust_command_t",
                                                   "controller_status_t", "rollouts_t")}


def decode(kind, data: bytes):
    """The message of LCM type `kind` in `data` (a signature trailer allowed), and the
    message's own bytes (without the trailer); ValueError if it is not one."""
    try:
        message = kind.decode(data)
    except (ValueError, struct.error, EOFError) as exc:
        raise ValueError(f"not a {kind.__name__}") from exc
    size = len(message.encode())
    if len(data) != size and not (len(data) == size + SIGNATURE_BYTES
                                  and data[size:size + len(SIGNATURE_MAGIC)] == SIGNATURE_MAGIC):
        raise ValueError(f"not a {kind.__name__}: {len(data)} bytes for a message of {size}")
    return message, data[:size]


#: An event's header in an LCM log (LCM's eventlog format, big-endian): the sync word,
#: the event number, the logger's timestamp (us), the channel's and the data's lengths. An
#: event takes this plus its channel and data.
_EVENT_HEADER = struct.Struct(">4sqqii")
_EVENT_HEADER_BYTES = _EVENT_HEADER.size
#: The sync word that starts every event of an LCM log.
_SYNC = b"\xed\xa1\xda\x01"
#: LCM's longest channel name (LCM_MAX_CHANNEL_NAME_LENGTH).
_MAX_CHANNEL = 63


def _check_log_file(path: Path) -> int:
    """The size of the log file `path`: ValueError naming it unless it is a regular file
    (a FIFO would block, a device never end)."""
    try:
        info = os.stat(path)
    except OSError as exc:
        raise ValueError(f"{path}: no such file" if isinstance(exc, FileNotFoundError)
                         else f"{path}: cannot read: {exc.strerror or exc}") from None
    if stat.S_ISDIR(info.st_mode):
        raise ValueError(f"{path}: is a folder, not an LCM log file")
    if not stat.S_ISREG(info.st_mode):
        raise ValueError(f"{path}: not a regular file, not an LCM log file")
    return info.st_size


def is_lcm_log(path: str | Path) -> bool:
    """True for a regular file that starts like an LCM log (its first event's sync word)."""
    path = Path(path)
    try:
        _check_log_file(path)
    except ValueError:
        return False
    with open(path, "rb") as f:
        return f.read(len(_SYNC)) == _SYNC


def _events(blob) -> tuple[list, int]:
    """(timestamp, channel, data) of every whole event in `blob`, and the bytes they take.
    Every header is checked before its event is taken: the sync word, a channel of 1 to 63
    bytes of UTF-8, a data length from 0 to what is left. At damage the parse resumes at the
    next sync word that starts a sound header; an event is never read past the end."""
    events, taken, pos, size = [], 0, 0, len(blob)
    while pos + _EVENT_HEADER_BYTES <= size:
        sync, _, stamp, channel_len, data_len = _EVENT_HEADER.unpack_from(blob, pos)
        start = pos + _EVENT_HEADER_BYTES
        end = start + channel_len + data_len
        channel = None
        if sync == _SYNC and 0 < channel_len <= _MAX_CHANNEL and 0 <= data_len and end <= size:
            try:
                channel = bytes(blob[start:start + channel_len]).decode("utf-8")
            except UnicodeDecodeError:
                channel = None
        if channel is None:  # damage: on to the next sync word
            pos = blob.find(_SYNC, pos + 1)
            if pos < 0:
                break
            continue
        events.append((stamp, channel, bytes(blob[start + channel_len:end])))
        taken += end - pos
        pos = end
    return events, taken


def read_events(path: str | Path) -> Iterator[tuple[int, str, bytes]]:
    """(logger timestamp in us, channel, data) of every event of an LCM log, in order;
    ValueError (naming the file) for a file that is missing, not regular or not an LCM log.
    tturt parses the format itself, every header checked against the bytes left (lcm
    1.5.3's reader overflows on a data length of 0x7FFFFFFF), and resumes after damage at
    the next sync word. What could not be read (garbage appended, an event cut short, a
    damaged stretch) is told once, by an InputWarning naming the file and the bytes."""
    import mmap

    from ..model.checks import InputWarning

    path = Path(path)
    size = _check_log_file(path)
    if size == 0:
        raise ValueError(f"{path}: an empty LCM log (no events)")
    with open(path, "rb") as file, mmap.mmap(file.fileno(), 0, access=mmap.ACCESS_READ) as blob:
        events, read = _events(blob)  # mapped, not read: a large log is paged in as parsed
    if not events:
        raise ValueError(f"{path}: not an LCM log (lcm-logger file): no event in its {size} bytes")
    if read < size:
        warnings.warn(f"{path}: a damaged or cut LCM log: {size - read} of its {size} bytes could not be read; "
                      f"read the {len(events)} whole events", InputWarning, stacklevel=2)
    yield from events


@dataclass
class RunLog:
    """Decoded messages. `*_t`: s from the first state on the logger's receive clock (one
    clock for every channel, whoever sent them); `*_utime`: the messages' own stamps, us
    (tturt-sim's clock for states: the simulated time in a lockstep SIL, the monotonic
    clock in a fixed-rate one; the controller's for commands)."""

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
    #: s from the first state, by the log's receive times: when each status was heard
    status_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: decoded rollouts_t: the predictive evaluations a controller published (debug.publish_rollouts)
    rollouts: list = field(default_factory=list)
    counts: dict = field(default_factory=dict)  #: messages per channel
    undecodable: int = 0
    #: messages refused when read with the key (read_log's key_file): forged, replayed, old
    refused_by_signature: int = 0
    state_utime: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    thrust_utime: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    #: the utime of the state each command was computed from (0: none, an inactive tick)
    thrust_state_utime: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    alpha_command: np.ndarray = field(default_factory=lambda: np.zeros(0))
    thrust_valid_us: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  #: 0: a stop command
    thrust_source: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    #: each state's vehicle_state_t.source (0: not stated)
    state_source: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    setpoint_utime: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    #: the run as tturt sil described it on RUN_CHANNEL (its last document), or None
    run_info: dict | None = None
    channels: dict = field(default_factory=lambda: dict(CHANNELS))
    path: str | None = None

    # --- the run ----------------------------------------------------------------------

    def controller_source(self) -> int | None:
        """The id of the controller that recorded the run: the source of most commands."""
        if len(self.thrust_source) == 0:
            return None
        return int(Counter(self.thrust_source.tolist()).most_common(1)[0][0])

    def own_commands(self) -> np.ndarray:
        """The mask of the thrust commands of controller_source()."""
        return self.thrust_source == self.controller_source()

    def plant_source(self) -> int | None:
        """The id of the run's plant: as tturt sil recorded it, else the source of most
        states (a flood of forged states of one id could outnumber the plant's: a tturt sil
        log says which is the plant)."""
        recorded = (self.run_info or {}).get("plant_source")
        if recorded is not None:
            return int(recorded)
        if len(self.state_source) == 0:
            return None
        return int(Counter(self.state_source.tolist()).most_common(1)[0][0])

    def own_states(self) -> np.ndarray:
        """The mask of the states of plant_source(): the ones the paired controller took."""
        return self.state_source == self.plant_source()

    def run_bounds(self) -> dict:
        """Where the run is: {start_utime, duration, end_utime, how}. A tturt sil log says
        (its first set point's utime and its duration); otherwise, or for a run cut short,
        the states the controller answered while active (the first and the last state a
        command was computed from)."""
        info = self.run_info or {}
        start, duration = info.get("start_utime"), info.get("duration")
        if start is not None and duration is not None:
            return {"start_utime": int(start), "duration": float(duration), "end_utime": None,
                    "how": "the run's start and duration, as tturt sil recorded them"}
        if len(self.state_utime) == 0:
            raise ValueError("the log holds no states")
        active = self.thrust_state_utime[self.own_commands()] if len(self.thrust_source) else np.zeros(0, np.int64)
        active = active[active > 0]
        if len(active) == 0:
            raise ValueError("the log holds no thrust command computed from a state: the controller never controlled")
        return {"start_utime": int(active[0] if start is None else start), "duration": None,
                "end_utime": int(active[-1]),
                "how": ("the states the controller answered while active (the log does not record its run)"
                        if start is None else "the run's start, to the last state the controller answered "
                        "(the run was cut short)")}

    def window(self) -> np.ndarray:
        """The mask of the run's states (tturt.run.metrics.run_window of run_bounds())."""
        if len(self.state_t) == 0 or len(self.setpoint_t) == 0:
            raise ValueError("the log holds no states or no set point")
        b = self.run_bounds()
        mask = run_metrics.run_window(self.state_utime, b["start_utime"], b["duration"], b["end_utime"])
        mask &= self.own_states()
        if not mask.any():
            raise ValueError("the log holds no state of its run")
        return mask

    def _setpoints_in_force(self) -> np.ndarray:
        """(N, 6) the set point in force at each state (the last one received before it)."""
        sp = np.clip(np.searchsorted(self.setpoint_t, self.state_t, side="right") - 1, 0, None)
        return self.eta_d[sp]

    def switches(self) -> int:
        """Tilts started: changes of configuration in the recording controller's commands."""
        own = self.own_commands() if len(self.thrust_source) else np.zeros(0, bool)
        return int(np.count_nonzero(np.diff(self.configuration[own].astype(int)))) if own.any() else 0

    def diverged_at(self) -> float | None:
        info = self.run_info or {}
        return None if info.get("diverged_at") is None else float(info["diverged_at"])

    def metrics(self) -> dict:
        """The run's metrics, by tturt.run.metrics: the same numbers as the SIL's report of
        the run that wrote the log (docs/logs.md), plus the number of states."""
        mask = self.window()
        b = self.run_bounds()
        t = (self.state_utime[mask] - b["start_utime"]) * 1e-6
        errors = run_metrics.tracking_errors(self.eta[mask], self._setpoints_in_force()[mask])
        dimless = run_metrics.dimensionless_errors(self.eta[mask], self._setpoints_in_force()[mask])
        return {**run_metrics.run_metrics(t, dimless, self.switches(), self.diverged_at(), errors),
                "states": int(np.count_nonzero(mask))}

    def status_series(self) -> dict:
        """The controller's mode and faults on as_result()'s timeline: each status of the run
        at the time of the last state heard before it. {t, mode, faults} arrays."""
        mask = self.window()
        b = self.run_bounds()
        last = np.searchsorted(self.state_t, self.status_t, side="right") - 1
        keep = (last >= 0) & mask[np.clip(last, 0, None)]
        t = (self.state_utime[last[keep]] - b["start_utime"]) * 1e-6
        mode = np.array([m.mode for m in self.status], dtype=float).reshape(-1)[keep]
        faults = np.array([m.faults for m in self.status], dtype=float).reshape(-1)[keep]
        return {"t": t, "mode": mode, "faults": faults}

    def evaluations(self) -> list[dict]:
        """The predictive evaluations the controller published (rollouts_t), within the run,
        on as_result()'s timeline (at the state each rolled forward from), as
        tturt.viewer.recording takes them: [{t, switch_now (K, 3), stay (K, 3),
        switch_now_cost, stay_cost, switched}]. [] for a log without them."""
        if not self.rollouts:
            return []
        b = self.run_bounds()
        mask = self.window()
        first, last = self.state_utime[mask][[0, -1]]
        evaluations = (rollouts_evaluation(m, (m.state_utime - b["start_utime"]) * 1e-6)
                       for m in self.rollouts if first <= m.state_utime <= last)
        return [e for e in evaluations if e is not None]

    def as_result(self) -> SimulationResult:
        """The run (window()) as a SimulationResult: one row per state, t in s from the
        run's start by the states' utimes, the thrust held from the last command before
        each state (by utime), dimensionless errors against the set point in force. Its
        metrics are metrics()'s; the simulator's figures apply."""
        mask = self.window()
        b = self.run_bounds()
        own = self.own_commands() if len(self.thrust_source) else np.zeros(0, bool)
        c_utime = self.thrust_utime[own]
        hold = np.searchsorted(c_utime, self.state_utime[mask], side="right") - 1
        has_command = hold >= 0
        hold = np.clip(hold, 0, None)
        n = int(np.count_nonzero(mask))
        if own.any():
            thrust = np.where(has_command[:, None], self.thrust[own][hold], 0.0)
            configuration = np.where(has_command, self.configuration[own][hold], 0)
            tilting = np.where(has_command, self.tilting[own][hold], False)
        else:
            thrust, configuration, tilting = np.zeros((n, 4)), np.zeros(n, np.int8), np.zeros(n, bool)
        t = (self.state_utime[mask] - b["start_utime"]) * 1e-6
        dimless = run_metrics.dimensionless_errors(self.eta[mask], self._setpoints_in_force()[mask])
        errors = run_metrics.tracking_errors(self.eta[mask], self._setpoints_in_force()[mask])
        switches, diverged_at = self.switches(), self.diverged_at()
        return SimulationResult(t=t, eta=self.eta[mask], nu=self.nu[mask], alpha=self.alpha[mask], thrust=thrust,
                                configuration=configuration.astype(np.int8), tilting=tilting.astype(bool),
                                dimless=dimless, switches=switches, diverged_at=diverged_at,
                                rk4_steps=0, options={"source": "lcm log", "path": self.path},
                                core_metrics=run_metrics.core_metrics(t, dimless, switches, diverged_at is not None,
                                                                      errors))


def rollouts_evaluation(m, t: float) -> dict | None:
    """A rollouts_t as the viewer shows an evaluation, at time `t` (s): {t, switch_now (K, 3),
    stay (K, 3), switch_now_cost, stay_cost, switched (the verdict)}; None for paths that are
    not whole points or not finite (not the controller's)."""
    paths = [np.asarray(p, dtype=float) for p in (m.switch_now_path, m.stay_path)]
    if any(len(p) % 3 or not np.all(np.isfinite(p)) for p in paths):
        return None
    return {"t": float(t), "switch_now": paths[0].reshape(-1, 3), "stay": paths[1].reshape(-1, 3),
            "switch_now_cost": float(m.switch_now_cost), "stay_cost": float(m.stay_cost),
            "switched": bool(m.switch_now)}


def _run_document(data: bytes) -> dict | None:
    try:
        document = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        return None
    return document if isinstance(document, dict) and document.get("kind") == RUN_KIND else None


def _signed(data: bytes) -> bool:
    """True for a message that ends with a signature trailer (the core's layout: its magic,
    a link id, a timestamp, an HMAC-SHA256; docs/signing.md)."""
    size, magic = _node.SIGNATURE_BYTES, _node.SIGNATURE_MAGIC
    return len(data) > size and data[-size:-size + len(magic)] == magic


class VerifiedEvents:
    """read_events, checked as the daemons check what they hear: with key_file (a signed
    log's key) every event on `channels` (the TTURT channels by default) is opened with it,
    those it refuses left out and counted in `refused`, the others stripped of their
    signature. Without a key, every event as it is, and a signed log says so once (an
    InputWarning: its messages are taken unverified). `counts`: every event per channel,
    refused or not. Iterate once."""

    def __init__(self, path: str | Path, key_file: str | None = None, channels=None):
        self.path = path
        self.link = None if key_file is None else _node.SignedLink(str(key_file), 0)  # ValueError: a bad key
        self.channels = set(CHANNELS.values() if channels is None else channels)
        self.refused = 0
        self.counts: dict[str, int] = {}

    def __iter__(self) -> Iterator[tuple[int, str, bytes]]:
        warned = False
        for stamp, channel, data in read_events(self.path):
            self.counts[channel] = self.counts.get(channel, 0) + 1
            if self.link is not None and channel in self.channels:
                verdict, data = self.link.open(channel, data, stamp)
                if verdict != "accepted":
                    self.refused += 1
                    continue
            elif self.link is None and not warned and channel in self.channels and _signed(data):
                from ..model.checks import InputWarning

                warned = True
                warnings.warn(f"{self.path}: a signed log read without its key: its messages are taken unverified "
                              "(give --key-file to take only what the daemons could accept)", InputWarning,
                              stacklevel=3)
            yield stamp, channel, data


#: The fingerprints of tturt 0.3's message types that 0.4 changed (states gained their
#: source and parameter digests, the status its digests): a log of 0.3 is told apart from
#: damage, and named.
OLDER_FORMATS = {bytes.fromhex("057f72dbbb9be7c9"): "vehicle_state_t", bytes.fromhex("04aa8cf8531c7fd8"): "controller_status_t"}


def _older_format_notice(path, older: dict) -> str:
    kinds = ", ".join(f"{n} {kind}" for kind, n in sorted(older.items()))
    return (f"{path}: {kinds} of tturt 0.3's format (before states carried their source and parameter digests): "
            "this tturt cannot decode them; read the log with tturt 0.3")


def read_log(path: str | Path, channels: dict | None = None, key_file: str | None = None) -> RunLog:
    """Decodes a log with tturt.msgs; raises ValueError (naming the file) if it is
    missing, not an LCM log, or empty. key_file: a signed log's key; every message on the
    TTURT channels is then verified as the daemons verify them (signature, link, replay,
    age against the logger's clock), and only what they could accept is taken (the
    others counted in `refused_by_signature`). A signed log read without it gives an
    InputWarning: its messages are taken unverified. A log of tturt 0.3 (its states in the
    older format) is a ValueError saying so; some such messages among new ones, an
    InputWarning."""
    from ..model.checks import InputWarning

    names = {**CHANNELS, **(channels or {})}
    types = _message_types()
    decoders = {names["state"]: types["vehicle_state_t"], names["setpoint"]: types["setpoint_t"],
                names["thrust"]: types["thrust_command_t"], names["status"]: types["controller_status_t"],
                names["rollouts"]: types["rollouts_t"]}
    rows: dict[str, list] = {name: [] for name in decoders}
    undecodable = 0
    older: dict[str, int] = {}
    run_info = None
    events = VerifiedEvents(path, key_file, decoders)
    for stamp, channel, data in events:
        if channel == RUN_CHANNEL:
            run_info = _run_document(data) or run_info
            continue
        decoder = decoders.get(channel)
        if decoder is None:
            continue
        try:
            rows[channel].append((stamp, decode(decoder, data)[0]))
        except ValueError:
            undecodable += 1
            kind = OLDER_FORMATS.get(bytes(data[:8]))
            if kind is not None:
                older[kind] = older.get(kind, 0) + 1
    if older and not rows[names["state"]]:
        raise ValueError(_older_format_notice(path, older))
    if older:
        warnings.warn(_older_format_notice(path, older) + " (counted as undecodable)", InputWarning, stacklevel=2)
    states, setpoints = rows[names["state"]], rows[names["setpoint"]]
    thrusts, statuses = rows[names["thrust"]], rows[names["status"]]
    t0 = states[0][0] if states else 0

    def times(messages):
        return np.array([(stamp - t0) * 1e-6 for stamp, _ in messages], dtype=float)

    def field_of(messages, name, width=1, dtype=float):
        values = np.array([getattr(m, name) for _, m in messages], dtype=dtype)
        return values.reshape(-1, width) if width > 1 else values

    return RunLog(
        state_t=times(states),
        eta=field_of(states, "eta", 6),
        nu=field_of(states, "nu", 6),
        alpha=field_of(states, "alpha"),
        thrust_t=times(thrusts),
        thrust=field_of(thrusts, "thrust", 4),
        configuration=field_of(thrusts, "configuration", 1, np.int8),
        tilting=field_of(thrusts, "tilting", 1, bool),
        setpoint_t=times(setpoints),
        eta_d=field_of(setpoints, "eta_d", 6),
        status=[m for _, m in statuses],
        status_t=times(statuses),
        rollouts=[m for _, m in rows[names["rollouts"]]],
        counts=events.counts,
        undecodable=undecodable,
        refused_by_signature=events.refused,
        state_utime=field_of(states, "utime", 1, np.int64),
        thrust_utime=field_of(thrusts, "utime", 1, np.int64),
        thrust_state_utime=field_of(thrusts, "state_utime", 1, np.int64),
        alpha_command=field_of(thrusts, "alpha_command"),
        thrust_valid_us=field_of(thrusts, "valid_us", 1, np.int64),
        state_source=field_of(states, "source", 1, np.int64),
        thrust_source=field_of(thrusts, "source", 1, np.int64),
        setpoint_utime=field_of(setpoints, "utime", 1, np.int64),
        run_info=run_info,
        channels=names,
        path=str(path),
    )


# --- CSV export ------------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def _variable_arrays(kind) -> frozenset[str]:
    """The fields of LCM type `kind` whose length its message gives (empty in a new one)."""
    sample = kind()
    return frozenset(name for name in kind.__slots__ if isinstance(getattr(sample, name), (list, tuple))
                     and len(getattr(sample, name)) == 0)


def message_columns(kind) -> list[str]:
    """The CSV columns of LCM type `kind`: its fields in order, fixed arrays as
    name_0..name_n, a variable-length array as one column (its values space-separated)."""
    sample = kind()
    columns = []
    for name in kind.__slots__:
        value = getattr(sample, name)
        if isinstance(value, (list, tuple)) and len(value):
            columns += [f"{name}_{i}" for i in range(len(value))]
        else:
            columns.append(name)
    return columns


def message_row(message) -> list:
    row = []
    variable = _variable_arrays(type(message))
    for name in type(message).__slots__:
        value = getattr(message, name)
        if name in variable:
            row.append(" ".join(repr(float(v)) for v in value))
            continue
        for item in (value if isinstance(value, (list, tuple)) else (value,)):
            row.append(int(item) if isinstance(item, bool) else item)
    return row


def _file_name(channel: str, taken: set) -> str:
    stem = re.sub(r"[^A-Za-z0-9_.-]", "_", channel).strip(".") or "channel"
    name, n = f"{stem}.csv", 1
    while name in taken:
        n += 1
        name = f"{stem}_{n}.csv"
    taken.add(name)
    return name


def export_csv(path: str | Path, folder: str | Path, key_file: str | None = None) -> dict:
    """Writes one CSV per channel of the log into `folder`: a header row of field names
    (log_utime, the logger's receive time in us, and log_t, s from the log's first event,
    then the message's fields, arrays as name_0..name_n), one row per message, numbers in
    their shortest exact form. Messages are decoded by their type's fingerprint, whatever
    the channel's name; tturt sil's run description goes to run.json. key_file: a signed
    log's key; the TTURT channels' messages it refuses are left out (VerifiedEvents). Returns
    {"files": {channel: [file, rows]}, "skipped": {channel: messages}}."""
    folder = Path(folder)
    types = {kind._get_packed_fingerprint(): kind for kind in _message_types().values()}
    writers: dict[str, tuple] = {}
    skipped: dict[str, int] = {}
    taken: set = {"run.json"}
    files: dict[str, list] = {}
    run_info = None
    first = None
    try:
        for stamp, channel, data in VerifiedEvents(path, key_file):
            first = stamp if first is None else first
            if channel == RUN_CHANNEL and (document := _run_document(data)) is not None:
                run_info = document
                continue
            kind = types.get(bytes(data[:8]))
            try:
                message = decode(kind, data)[0] if kind is not None else None
            except ValueError:
                message = None
            if message is None:
                skipped[channel] = skipped.get(channel, 0) + 1
                continue
            key = (channel, kind)
            if key not in writers:
                clash = any(c == channel for c, _ in writers)  # one channel, two types: one file each
                label = f"{channel} ({kind.__name__})" if clash else channel
                name = _file_name(f"{channel}_{kind.__name__}" if clash else channel, taken)
                handle = open(folder / name, "w", newline="")
                writer = csv_writer(handle)
                writer.writerow(["log_utime", "log_t", *message_columns(kind)])
                writers[key] = (handle, writer, label)
                files[label] = [str(folder / name), 0]
            handle, writer, label = writers[key]
            writer.writerow([stamp, (stamp - first) * 1e-6, *message_row(message)])
            files[label][1] += 1
    finally:
        for handle, _, _ in writers.values():
            handle.close()
    if run_info is not None:
        (folder / "run.json").write_text(json.dumps(run_info, indent=2) + "\n")
        files[RUN_CHANNEL] = [str(folder / "run.json"), 1]
    return {"files": files, "skipped": skipped}


__all__ = ["CHANNELS", "RUN_CHANNEL", "RunLog", "decode", "export_csv", "read_events", "read_log"]
