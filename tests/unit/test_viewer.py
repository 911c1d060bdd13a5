"""`tturt view` (the viewer extra): the recording's geometry against the core's model, and
the .rrd read back with rerun's own reader against the run's arrays."""
from __future__ import annotations

import math

import numpy as np
import pytest

import tturt
from tturt import _core
from tturt.viewer import recording
from rrd_helpers import read_rrd as _read, seconds as _seconds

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


def test_a_60_s_run_is_a_small_recording(saved):
    r, path, counts = saved
    assert counts == {"frames_3d": 3001, "ticks": len(r.t), "evaluations": 0} and len(r.t) == 6000
    assert path.stat().st_size < 20e6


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


def test_the_predictive_policys_rollouts_are_the_evaluations_the_run_made(tmp_path):
    r = tturt.simulate(SIM.eta0, SIM.eta_d, tilt_duration=1.5, switching_policy="predictive")
    evaluations = recording.predictive_evaluations(r)
    assert len(evaluations) >= 2
    # Every switch of this run came out of an evaluation that chose it, and the choice is
    # the lower cost of the two rollouts.
    assert sum(e["switched"] for e in evaluations) == r.switches
    for e in evaluations:
        assert e["switched"] == (e["switch_now_cost"] < e["stay_cost"])
        np.testing.assert_array_equal(e["switch_now"][0], r.eta[e["tick"]])  # both from the measured state
        np.testing.assert_array_equal(e["stay"][0], r.eta[e["tick"]])
        assert e["switch_now"].shape[1] == 6 and len(e["switch_now"]) > 100
        assert not np.array_equal(e["switch_now"][-1], e["stay"][-1])  # two different futures
    # The rollout's "stay" branch follows the real run while the controller indeed stays
    # (the same model, the same law: still water, no model error), for the first ticks.
    first = evaluations[0]
    k = first["tick"]
    np.testing.assert_allclose(first["switch_now"][1, :3], r.eta[k + 1, :3], atol=1e-9)  # it switched: that branch
    pytest.importorskip("rerun", reason="the viewer extra")
    path = tmp_path / "p.rrd"
    assert recording.save(r, path)["evaluations"] == len(evaluations)
    strips = _read(path)["/world/rollouts"]
    assert len(strips["LineStrips3D:strips"]) == len(evaluations)
    np.testing.assert_allclose(np.array(strips["LineStrips3D:strips"][0][0]), first["switch_now"][:, :3], atol=1e-6)


def test_no_rollouts_for_another_policy_or_a_noisy_run():
    assert recording.predictive_evaluations(tturt.simulate(SIM.eta0, SIM.eta_d, t_end=10.0)) == []
    noisy = tturt.simulate(SIM.eta0, SIM.eta_d, t_end=10.0, switching_policy="predictive", eta_noise_std=0.001, seed=2)
    assert recording.predictive_evaluations(noisy) == []  # the recorded states are not what the controller saw


def test_the_layout_shows_every_time_series_the_recording_holds(saved):
    """rerun's own layout left some series out (errors of z, pitch and yaw, thrust 4, the
    tilt angle): the recording's blueprint gives each group a view."""
    from fnmatch import fnmatch

    _, path, _ = saved
    plotted = [c for _, contents in recording.SERIES_VIEWS for c in contents]
    series = [e for e in _read(path) if e.split("/")[1] in ("errors", "thrust", "tilt")]
    assert len(series) == 6 + 1 + 5 + 3  # the errors and the band; thrusts and limit; tilt angle, configuration, tilting
    for entity in series:
        assert any(fnmatch(entity.lstrip("/"), c.replace("**", "*")) for c in plotted), entity
