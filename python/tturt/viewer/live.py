"""A running daemon's channels into rerun, as they arrive: `tturt view --live`.

It listens through the crash-proof listener `tturt sil` uses (tturt._bus, LCM's C++ API)
on the TTURT channels (the controller's rollouts too, when it publishes them:
debug.publish_rollouts); with a key file, only messages whose signature checks (SignedLink,
the daemons' own) are shown, the others counted. The entities are the recording's
(tturt.viewer.recording): the vehicle's pose and thrust arrows at most `rate_3d` a second,
every state's pose and every command's thrusts and the status's errors as time series, on
the timeline `time` (s of the state's utime since the first one heard).
"""
from __future__ import annotations

import math
import select
import time
from typing import Any

import numpy as np

from .._ext import _core
from . import recording


class LiveView:
    """Logs what the bus carries to the current rerun recording (`rr`: the rerun module)."""

    def __init__(self, rr: Any, url: str, link=None, rate_3d: float = recording.RATE_3D,
                 vehicle=None, max_thrust: float = 60.0):
        """`link`: a tturt._node.SignedLink whose key the messages must be signed with, or None."""
        from .. import msgs
        from ..vehicle.daemons import LcmBus
        from ..vehicle.lcmlog import CHANNELS, decode, rollouts_evaluation
        from ..vehicle.sil import with_receive_buffer

        self.rr, self.decode, self.evaluation = rr, decode, rollouts_evaluation
        self.link = link
        # A burst (a lockstep SIL runs many times real time) waits in the socket's buffer
        # while each message is logged, instead of overflowing the kernel's default.
        self.bus = LcmBus(with_receive_buffer(url))
        vehicle = vehicle or _core.VehicleParams()
        self.places, self.direction = recording.thruster_geometry(vehicle.width, vehicle.length)
        self.scale = recording.ARROW_AT_LIMIT / max_thrust
        self.period_3d = 1.0 / rate_3d
        self.t0: int | None = None
        self.now = 0.0  # s: the time last set
        self.viewer_closed = False
        self.last_3d = -math.inf
        self.alpha = 0.0
        self.counts = {"states": 0, "commands": 0, "status": 0, "setpoints": 0, "evaluations": 0, "refused": 0,
                       "undecodable": 0}
        # The LCM type and handler of each channel, formed once: on_message runs per message.
        self.kinds = {CHANNELS["state"]: (msgs.vehicle_state_t, self.on_state),
                      CHANNELS["thrust"]: (msgs.thrust_command_t, self.on_thrust),
                      CHANNELS["status"]: (msgs.controller_status_t, self.on_status),
                      CHANNELS["setpoint"]: (msgs.setpoint_t, self.on_setpoint),
                      CHANNELS["rollouts"]: (msgs.rollouts_t, self.on_rollouts)}
        for channel in self.kinds:
            self.bus.subscribe(channel, self.on_message)
        self.position_reference = _core.ControllerParams().position_reference
        recording.log_vehicle(rr, vehicle, self.places)

    def _time(self, utime: int) -> None:
        if self.t0 is None:
            self.t0 = utime
        self.now = (utime - self.t0) * 1e-6
        self.rr.set_time("time", duration=self.now)

    def on_message(self, channel: str, data: bytes) -> None:
        if self.link is not None:
            verdict, data = self.link.open(channel, data, time.time_ns() // 1000)
            if verdict != "accepted":
                self.counts["refused"] += 1
                return
        kind, handler = self.kinds[channel]
        try:
            message, _ = self.decode(kind, data)
        except ValueError:
            self.counts["undecodable"] += 1
            return
        handler(message)

    def on_state(self, m) -> None:
        rr, eta = self.rr, np.asarray(m.eta, dtype=float)
        if not np.all(np.isfinite(eta)):
            self.counts["undecodable"] += 1
            return
        self.counts["states"] += 1
        self._time(m.utime)
        self.alpha = float(m.alpha)
        t = (m.utime - self.t0) * 1e-6
        for i, name in enumerate(recording.NAMES):
            rr.log(f"pose/{name}", rr.Scalars(eta[i] if i < 3 else math.degrees(eta[i])))
        rr.log("tilt/alpha_deg", rr.Scalars(math.degrees(self.alpha)))
        if t - self.last_3d >= self.period_3d - 1e-9:
            self.last_3d = t
            rr.log("world/vehicle", rr.Transform3D(translation=eta[:3],
                                                   quaternion=recording.quaternions_xyzw(eta[None, :])[0]))

    def on_thrust(self, m) -> None:
        rr, thrust = self.rr, np.asarray(m.thrust, dtype=float)
        self.counts["commands"] += 1
        if self.t0 is None:
            return  # no state yet: no time to put it at
        self._time(m.state_utime if m.state_utime else m.utime)
        for j in range(4):
            rr.log(f"thrust/f{j + 1}", rr.Scalars(thrust[j]))
        rr.log("tilt/configuration", rr.Scalars(float(m.configuration)))
        rr.log("tilt/tilting", rr.Scalars(float(m.tilting)))
        rr.log("world/vehicle/thrust", rr.Arrows3D(origins=self.places,
                                                   vectors=self.direction(self.alpha) * (thrust[:, None] * self.scale)))

    def on_status(self, m) -> None:
        self.counts["status"] += 1
        if self.t0 is None:
            return
        for i, name in enumerate(recording.NAMES):
            self.rr.log(f"errors/{name}", self.rr.Scalars(float(m.dimless[i])))
        self.rr.log("status/mode", self.rr.Scalars(float(m.mode)))
        self.rr.log("status/faults", self.rr.Scalars(float(m.faults)))

    def on_setpoint(self, m) -> None:
        self.counts["setpoints"] += 1
        eta_d = np.asarray(m.eta_d, dtype=float)
        if not np.all(np.isfinite(eta_d)):
            return
        recording.log_setpoint(self.rr, eta_d, self.position_reference)

    def on_rollouts(self, m) -> None:
        """An evaluation the controller published (debug.publish_rollouts), at the time of
        the state it rolled forward from."""
        if self.t0 is None:
            return
        evaluation = self.evaluation(m, (m.state_utime - self.t0) * 1e-6)
        if evaluation is None:
            self.counts["undecodable"] += 1
            return
        self.counts["evaluations"] += 1
        recording.log_rollouts(self.rr, [evaluation])
        self.rr.set_time("time", duration=self.now)  # back to the last state's: status and thrust follow

    #: s between two looks at whether the viewer is still there (run's `alive`)
    ALIVE_EVERY = 0.5

    def run(self, seconds: float | None, alive=None) -> dict:
        """Listens for `seconds` (None: until Ctrl-C or SIGTERM, each ending it cleanly, the
        recording written), or until `alive()` (asked every ALIVE_EVERY s) says the viewer
        is gone (viewer_closed then True); returns the counts."""
        import signal

        stop = []
        previous = signal.signal(signal.SIGTERM, lambda *_: stop.append(True))  # tturt sil --view ends it so
        end = math.inf if seconds is None else time.monotonic() + seconds
        looked = time.monotonic()
        try:
            while not stop and (remaining := end - time.monotonic()) > 0:
                if select.select([self.bus.fileno()], [], [], min(remaining, 0.2))[0]:
                    self.bus.handle_timeout(0)
                if alive is not None and time.monotonic() - looked >= self.ALIVE_EVERY:
                    looked = time.monotonic()
                    if not alive():
                        self.viewer_closed = True
                        break
            if not self.viewer_closed:
                self.drain()  # what arrived before the stop is still shown: a SIL's last evaluation
        except KeyboardInterrupt:
            pass
        finally:
            signal.signal(signal.SIGTERM, previous)
        return dict(self.counts)

    #: s at most to log what waits in the bus when the view is told to stop
    DRAIN_SECONDS = 2.0

    def drain(self) -> None:
        """Logs the messages already received, for at most DRAIN_SECONDS."""
        end = time.monotonic() + self.DRAIN_SECONDS
        while time.monotonic() < end and select.select([self.bus.fileno()], [], [], 0.05)[0]:
            self.bus.handle_timeout(0)
