"""`tturt view` (the viewer extra): the recording's geometry against the core's model, and
the .rrd read back with rerun's own reader against the run's arrays."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import tturt
from tturt import _core
from tturt.viewer import recording

SIM = tturt.SCENARIOS["simulation"]


def test_the_quaternions_are_the_cores_rotation():
    rng = np.random.default_rng(3)
    eta = np.c_[rng.uniform(-1, 1, (20, 3)), rng.uniform(-math.pi / 2.2, math.pi / 2.2, (20, 3))]
    for row, q in zip(eta, recording.quaternions_xyzw(eta)):
        x, y, z, w = q
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(r, _core.rotation(row), atol=1e-12)


def test_the_thrusters_places_and_directions_make_the_cores_b_at_every_angle():
    v = _core.VehicleParams()
    places, direction = recording.thruster_geometry(v.width, v.length)
    np.testing.assert_allclose(np.abs(places[:, :2]), [[v.length / 2, v.width / 2]] * 4, atol=1e-12)
    for alpha in np.linspace(0, math.pi / 2, 7):
        b = np.asarray(_core.thrust_matrix(alpha, v.width, v.length))
        d = direction(alpha)
        np.testing.assert_allclose(d * np.linalg.norm(b[:3].T, axis=1, keepdims=True), b[:3].T, atol=1e-12)
        np.testing.assert_allclose(np.cross(places, b[:3].T), b[3:].T, atol=1e-12)


def test_the_3d_is_decimated_and_keeps_the_last_frame():
    t = np.arange(6000) * 0.01
    every = recording.decimated(t, 50.0)
    assert every[0] == 0 and every[-1] == 5999 and np.all(np.diff(t[every[:-1]]) >= 0.02 - 1e-9)
    assert len(every) == 3001


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    pytest.importorskip("rerun", reason="the viewer extra: pip install '.[viewer]'")
    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=0.6, max_thrust=60.0, current=[0.1, 0.0, 0.0])
    path = tmp_path_factory.mktemp("view") / "run.rrd"
    counts = recording.save(r, path)
    return r, path, counts


def _read(path) -> dict:
    """The recording read back with rerun's own reader: {entity path: {column: numpy array}},
    a chunk's rows concatenated in time order (static entities: their one row)."""
    from rerun.chunk import RrdReader

    entities: dict = {}
    for chunk in RrdReader(str(path)).stream():
        batch = chunk.to_record_batch()
        columns = entities.setdefault(chunk.entity_path, {})
        for name in batch.schema.names:
            if name.startswith("rerun.controls"):
                continue
            values = batch.column(name).to_pylist()
            columns.setdefault(name, []).extend(values)
    for columns in entities.values():
        if "time" in columns:
            order = np.argsort([t.total_seconds() if hasattr(t, "total_seconds") else t for t in columns["time"]],
                               kind="stable")
            for name in columns:
                columns[name] = [columns[name][i] for i in order]
    return entities


def test_a_60_s_run_is_a_small_recording(saved):
    r, path, counts = saved
    assert counts == {"frames_3d": 3001, "ticks": len(r.t)} and len(r.t) == 6000
    assert path.stat().st_size < 20e6


def _seconds(times) -> np.ndarray:
    return np.array([t.total_seconds() if hasattr(t, "total_seconds") else t * 1e-9 for t in times])


def test_the_recording_holds_the_runs_arrays(saved):
    r, path, _ = saved
    got = _read(path)
    every = recording.decimated(r.t, recording.RATE_3D)
    vehicle = got["/world/vehicle"]
    np.testing.assert_allclose(_seconds(vehicle["time"]), r.t[every], atol=1e-9)
    translation = np.array([row[0] for row in vehicle["Transform3D:translation"]])
    np.testing.assert_allclose(translation, r.eta[every, :3], atol=1e-6)  # float32 in the file
    quaternion = np.array([row[0] for row in vehicle["Transform3D:quaternion"]])
    np.testing.assert_allclose(quaternion, recording.quaternions_xyzw(r.eta[every]), atol=1e-6)
    for i, name in enumerate(recording.NAMES):  # every tick, not decimated
        series = got[f"/errors/{name}"]
        np.testing.assert_allclose(_seconds(series["time"]), r.t, atol=1e-9)
        np.testing.assert_allclose([v[0] for v in series["Scalars:scalars"]], r.dimless[:, i], rtol=1e-12)
    np.testing.assert_allclose([v[0] for v in got["/thrust/f3"]["Scalars:scalars"]], r.thrust[:, 2])
    assert {v[0] for v in got["/thrust/limit"]["Scalars:scalars"]} == {60.0}
    np.testing.assert_allclose([v[0] for v in got["/tilt/alpha_deg"]["Scalars:scalars"]], np.degrees(r.alpha))
    # The thrust arrows at a frame where the vehicle thrusts: along B(alpha)'s force
    # columns, 0.3 m at the 60 N limit, from the thrusters' places.
    k = int(np.flatnonzero(np.abs(r.thrust[every]).max(axis=1) > 5.0)[0])
    i = every[k]
    arrows = got["/world/vehicle/thrust"]
    v = _core.VehicleParams()
    b = np.asarray(_core.thrust_matrix(r.alpha[i], v.width, v.length))[:3].T
    expected = b / np.linalg.norm(b, axis=1, keepdims=True) * (r.thrust[i, :, None] * 0.3 / 60.0)
    np.testing.assert_allclose(np.array(arrows["Arrows3D:vectors"][k]), expected, atol=1e-6)
    places, _ = recording.thruster_geometry(v.width, v.length)
    np.testing.assert_allclose(np.array(arrows["Arrows3D:origins"][k]), places, atol=1e-6)
    # The context: the set point, the allowable box (+-0.1 m), the current, the path.
    np.testing.assert_allclose(got["/world/allowable"]["Boxes3D:half_sizes"][0], [[0.1, 0.1, 0.1]], atol=1e-7)
    np.testing.assert_allclose(got["/world/setpoint"]["Transform3D:translation"][0], [SIM.eta_d[:3]], atol=1e-7)
    np.testing.assert_allclose(got["/world/current"]["Arrows3D:vectors"][0], [[0.1, 0.0, 0.0]], atol=1e-7)
    assert len(got["/world/path"]["LineStrips3D:strips"][0][0]) == len(every)


def _tturt(*args, env_extra=None, tmp=None):
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "TTURT_DEBUG")}
    return subprocess.run([sys.executable, "-m", "tturt.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=120, cwd=tmp, env=env)


def test_tturt_view_saves_a_simulate_folder_and_a_log(tmp_path, saved):
    proc = _tturt("simulate", "--tilt-duration", "1.5", "--t-end", "10", "--out", tmp_path / "run", "--plot", "")
    assert proc.returncode in (0, 3), proc.stderr
    proc = _tturt("view", tmp_path / "run", "--save", tmp_path / "run.rrd")
    assert proc.returncode == 0, proc.stderr
    assert "1000 ticks, 501 3D frames" in proc.stderr and (tmp_path / "run.rrd").stat().st_size > 1000


def _log_of_other_channels(folder):
    import lcm

    path = folder / "other.lcmlog"
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for k in range(5):
        log.write_event(1000 * k, "SOMETHING_ELSE", b"\x00" * 8)
    log.close()
    return path


@pytest.mark.parametrize("make, message", [
    (lambda d: d / "missing.yaml", "no such file"),
    (lambda d: d, "a folder without scenario.yaml"),
    (_log_of_other_channels, "without TTURT_STATE messages"),
])
def test_tturt_view_refuses_bad_sources_in_one_line(tmp_path, make, message):
    source = make(tmp_path)
    proc = _tturt("view", source, "--save", tmp_path / "x.rrd")
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.rrd").exists()


def test_tturt_view_without_the_extra_says_which_to_install(tmp_path):
    code = ("import sys; sys.modules['rerun'] = None\n"
            "from tturt.cli import main\nsys.exit(main(['view', 'x.yaml', '--save', 'x.rrd']))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert proc.returncode == 2 and "pip install 'tturt[viewer]'" in proc.stderr, proc.stderr
