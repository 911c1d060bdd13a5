"""An LCM log of the TTURT channels as MCAP (`tturt log export --mcap`), for Foxglove,
PlotJuggler and rerun without tturt: Foxglove's well-known schemas (protobuf) for what they
draw, and the TTURT messages themselves as JSON (with a JSON schema) for the time series.

Topics (log time: the logger's timestamp of each event):

- `/tf` (foxglove.FrameTransform): `ned` -> `vehicle`, the pose of every state;
- `/tturt/pose` (foxglove.PoseInFrame, frame `ned`): the same pose;
- `/tturt/thrusters` (foxglove.JointStates): per thruster T1..T4 its tilt (position, rad,
  the state's measured angle) and its commanded thrust (effort, N) of every command;
- `/tturt/thrust_arrows` (foxglove.SceneUpdate, frame `vehicle`): one arrow per thruster
  along its force, 0.3 m at 60 N;
- `/tturt/rollouts` (foxglove.SceneUpdate, frame `ned`): with `debug.publish_rollouts`, the
  predictive policy's two rollouts of each evaluation as line strips ("switch now" orange,
  "stay" blue, the branch taken wider), as `tturt view` draws them;
- `/tturt/state`, `/tturt/thrust`, `/tturt/status`, `/tturt/setpoint`, `/tturt/rollouts_t`
  (JSON): every field of each TTURT message (eta, nu, alpha, source, digests; thrust,
  configuration, tilting; dimless, mode, faults, timing; eta_d; the rollouts' paths and costs).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .._ext import _core
from . import recording

#: The optional packages it needs: the `mcap` extra.
EXTRA = "pip install 'tturt[mcap]' (mcap, mcap-protobuf-support, foxglove-schemas-protobuf)"


def _modules():
    try:
        from foxglove_schemas_protobuf import (ArrowPrimitive_pb2, Color_pb2, FrameTransform_pb2, JointState_pb2,
                                               JointStates_pb2, LinePrimitive_pb2, Point3_pb2, Pose_pb2,
                                               PoseInFrame_pb2, Quaternion_pb2, SceneEntity_pb2, SceneUpdate_pb2,
                                               Vector3_pb2)
        from mcap.writer import Writer
        from mcap_protobuf.writer import register_schema
    except ImportError:
        raise ValueError(f"--mcap needs the mcap extra: {EXTRA}") from None
    return {"ArrowPrimitive_pb2": ArrowPrimitive_pb2, "Color_pb2": Color_pb2, "FrameTransform_pb2": FrameTransform_pb2,
            "JointState_pb2": JointState_pb2, "JointStates_pb2": JointStates_pb2, "Pose_pb2": Pose_pb2,
            "LinePrimitive_pb2": LinePrimitive_pb2, "Point3_pb2": Point3_pb2,
            "PoseInFrame_pb2": PoseInFrame_pb2, "Quaternion_pb2": Quaternion_pb2, "SceneEntity_pb2": SceneEntity_pb2,
            "SceneUpdate_pb2": SceneUpdate_pb2, "Vector3_pb2": Vector3_pb2, "Writer": Writer,
            "register_schema": register_schema}


def _json_schema(message) -> dict:
    """A JSON schema of an LCM message's fields (numbers, booleans, lists of numbers)."""
    properties = {}
    for name in message.__slots__:
        value = getattr(message, name)
        if isinstance(value, bool):
            properties[name] = {"type": "boolean"}
        elif isinstance(value, (list, tuple)):
            properties[name] = {"type": "array", "items": {"type": "number"}}
        else:
            properties[name] = {"type": "number"}
    return {"type": "object", "title": f"tturt.{type(message).__name__}", "properties": properties}


def _as_dict(message) -> dict:
    return {name: (list(getattr(message, name)) if isinstance(getattr(message, name), (list, tuple))
                   else getattr(message, name)) for name in message.__slots__}


def _arrow_orientation(direction: np.ndarray):
    """(x, y, z, w) turning the x axis onto `direction` (a unit vector)."""
    x = np.array([1.0, 0.0, 0.0])
    axis = np.cross(x, direction)
    s, c = np.linalg.norm(axis), float(np.dot(x, direction))
    if s < 1e-12:
        return (0.0, 0.0, 0.0, 1.0) if c > 0 else (0.0, 0.0, 1.0, 0.0)
    axis /= s
    half = 0.5 * math.atan2(s, c)
    return (*(axis * math.sin(half)), math.cos(half))


class _Out:
    """An MCAP writer's channels, registered at first use, and the message count per topic."""

    def __init__(self, m: dict, stream):
        self.m, self.writer, self.channels, self.counts = m, m["Writer"](stream), {}, {}
        self.writer.start(profile="", library="tturt")

    def _channel(self, topic: str, register) -> int:
        if topic not in self.channels:
            self.channels[topic] = register()
        return self.channels[topic]

    def _put(self, topic: str, channel: int, data: bytes, ns: int) -> None:
        self.writer.add_message(channel_id=channel, log_time=ns, publish_time=ns, data=data)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def json(self, topic: str, message, ns: int) -> None:
        def register():
            schema = _json_schema(message)
            schema_id = self.writer.register_schema(name=schema["title"], encoding="jsonschema",
                                                    data=json.dumps(schema).encode())
            return self.writer.register_channel(topic=topic, message_encoding="json", schema_id=schema_id)

        self._put(topic, self._channel(topic, register), json.dumps(_as_dict(message)).encode(), ns)

    def proto(self, topic: str, message, ns: int) -> None:
        def register():
            schema_id = self.m["register_schema"](self.writer, type(message))
            return self.writer.register_channel(topic=topic, message_encoding="protobuf", schema_id=schema_id)

        for stamped in getattr(message, "entities", None) or [message]:  # a scene update: its entities
            stamped.timestamp.FromNanoseconds(ns)
        self._put(topic, self._channel(topic, register), message.SerializeToString(), ns)


def _pose_protos(m: dict, state) -> list:
    """(/tf, /tturt/pose) of a state."""
    eta = np.asarray(state.eta, dtype=float)
    q = recording.quaternions_xyzw(eta[None, :])[0]
    rotation = m["Quaternion_pb2"].Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])
    translation = m["Vector3_pb2"].Vector3(x=eta[0], y=eta[1], z=eta[2])
    tf = m["FrameTransform_pb2"].FrameTransform(parent_frame_id="ned", child_frame_id="vehicle",
                                               translation=translation, rotation=rotation)
    pose = m["PoseInFrame_pb2"].PoseInFrame(frame_id="ned", pose=m["Pose_pb2"].Pose(
        position=m["Vector3_pb2"].Vector3(x=eta[0], y=eta[1], z=eta[2]), orientation=rotation))
    return [("/tf", tf), ("/tturt/pose", pose)]


def _thrust_protos(m: dict, command, alpha: float, places, direction) -> list:
    """(/tturt/thrusters, /tturt/thrust_arrows) of a command, at the measured tilt `alpha`."""
    thrust = np.asarray(command.thrust, dtype=float)
    joints = m["JointStates_pb2"].JointStates(joints=[
        m["JointState_pb2"].JointState(name=f"T{j + 1}", position=alpha, effort=float(thrust[j])) for j in range(4)])
    arrows = []
    for j, d in enumerate(direction(alpha)):
        length = abs(thrust[j]) * recording.ARROW_AT_LIMIT / 60.0
        x, y, z, w = _arrow_orientation(d if thrust[j] >= 0 else -d)
        place = m["Vector3_pb2"].Vector3(x=places[j][0], y=places[j][1], z=places[j][2])
        arrows.append(m["ArrowPrimitive_pb2"].ArrowPrimitive(
            pose=m["Pose_pb2"].Pose(position=place, orientation=m["Quaternion_pb2"].Quaternion(x=x, y=y, z=z, w=w)),
            shaft_length=0.8 * length, head_length=0.2 * length, shaft_diameter=0.02, head_diameter=0.04,
            color=m["Color_pb2"].Color(r=1.0, g=0.55, b=0.0, a=1.0)))
    entity = m["SceneEntity_pb2"].SceneEntity(frame_id="vehicle", id="thrust", arrows=arrows)
    return [("/tturt/thrusters", joints), ("/tturt/thrust_arrows", m["SceneUpdate_pb2"].SceneUpdate(entities=[entity]))]


#: The rollouts' colours, as tturt view draws them: "switch now" orange, "stay" blue.
ROLLOUT_COLOURS = {"switch_now": (1.0, 0.55, 0.0), "stay": (0.24, 0.47, 1.0)}


def _rollout_protos(m: dict, rollouts) -> list:
    """(/tturt/rollouts,) of a rollouts_t: its two paths as line strips in `ned`; none for
    paths that are not whole, finite points (not the controller's)."""
    from ..vehicle.lcmlog import rollouts_evaluation

    evaluation = rollouts_evaluation(rollouts, 0.0)
    if evaluation is None:
        return []
    line = m["LinePrimitive_pb2"].LinePrimitive
    lines = []
    for branch, (r, g, b) in ROLLOUT_COLOURS.items():
        taken = evaluation["switched"] == (branch == "switch_now")
        lines.append(line(type=line.LINE_STRIP, thickness=0.024 if taken else 0.008,
                          points=[m["Point3_pb2"].Point3(x=p[0], y=p[1], z=p[2]) for p in evaluation[branch]],
                          color=m["Color_pb2"].Color(r=r, g=g, b=b, a=1.0)))
    entity = m["SceneEntity_pb2"].SceneEntity(frame_id="ned", id="rollouts", lines=lines)
    return [("/tturt/rollouts", m["SceneUpdate_pb2"].SceneUpdate(entities=[entity]))]


def export_mcap(log_path: str | Path, out: str | Path, key_file: str | None = None) -> dict:
    """Writes the log's TTURT messages to `out` (MCAP); returns the message count per topic.
    key_file: a signed log's key; the messages it refuses are left out."""
    m = _modules()
    from .. import msgs
    from ..vehicle.lcmlog import CHANNELS, VerifiedEvents, decode

    kinds = {CHANNELS["state"]: ("state", msgs.vehicle_state_t), CHANNELS["thrust"]: ("thrust", msgs.thrust_command_t),
             CHANNELS["status"]: ("status", msgs.controller_status_t),
             CHANNELS["setpoint"]: ("setpoint", msgs.setpoint_t),
             CHANNELS["rollouts"]: ("rollouts_t", msgs.rollouts_t)}
    events = [e for e in VerifiedEvents(log_path, key_file) if e[1] in kinds]
    if not events:
        raise ValueError(f"{log_path}: no TTURT messages (channels {', '.join(kinds)})")
    vehicle = _core.VehicleParams()
    places, direction = recording.thruster_geometry(vehicle.width, vehicle.length)
    alpha = 0.0  # the last state's measured tilt: the thrusters' angle for the commands
    with open(out, "wb") as stream:
        out_ = _Out(m, stream)
        for stamp_us, channel, data in events:
            name, kind = kinds[channel]
            try:
                message, _ = decode(kind, data)
            except ValueError:
                continue
            ns = int(stamp_us) * 1000
            out_.json(f"/tturt/{name}", message, ns)
            if name == "state":
                alpha = float(message.alpha)
                protos = _pose_protos(m, message)
            elif name == "thrust":
                protos = _thrust_protos(m, message, alpha, places, direction)
            elif name == "rollouts_t":
                protos = _rollout_protos(m, message)
            else:
                protos = []
            for topic, proto in protos:
                out_.proto(topic, proto, ns)
        out_.writer.finish()
    return out_.counts
