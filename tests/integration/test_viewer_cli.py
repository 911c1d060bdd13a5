"""`tturt view` on the command line: a run folder, bad sources, the missing extra, and
--live on a running lockstep SIL (its log is the truth the live recording is checked
against)."""
from __future__ import annotations

import subprocess

import numpy as np
import sys

import pytest

from lcm_helpers import unique_url
from rrd_helpers import read_rrd as _read
from cli_helpers import tturt_cli

pytestmark = pytest.mark.slow
rerun = pytest.importorskip("rerun", reason="the viewer extra: pip install '.[viewer]'")


def _tturt(*args):
    return tturt_cli(*args, timeout=120, env_drop=("DISPLAY", "WAYLAND_DISPLAY", "TTURT_DEBUG"))


def test_tturt_view_saves_a_simulate_folder(tmp_path):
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
    (lambda d: d, "a folder without scenario.yaml, results.json or runs.jsonl"),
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


@pytest.mark.lcm
def test_the_live_view_records_what_a_running_sil_sends(tmp_path):
    """The viewer listens first; a lockstep SIL (6 s simulated, about a second of wall
    time) runs meanwhile; every pose and thrust the viewer recorded is one the SIL's log holds."""
    from tturt.vehicle.lcmlog import read_log

    url = unique_url()
    view = subprocess.Popen([sys.executable, "-m", "tturt.cli", "view", "--live", "--lcm-url", url, "--duration", "3",
                             "--save", str(tmp_path / "live.rrd")], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    assert "listening on" in view.stderr.readline()  # subscribed: nothing the SIL sends is missed
    sil = _tturt("sil", "--duration", "6", "--lockstep", "--lcm-url", url, "--log", tmp_path / "s.lcmlog", "--quiet")
    assert sil.returncode in (0, 3), sil.stderr
    _, err = view.communicate(timeout=60)
    assert view.returncode == 0, err
    log = read_log(tmp_path / "s.lcmlog")
    got = _read(tmp_path / "live.rrd")
    x = [v[0] for v in got["/pose/x"]["Scalars:scalars"]]
    assert len(x) >= 0.9 * len(log.state_t), (len(x), len(log.state_t))
    assert set(x) <= set(float(v) for v in log.eta[:, 0])
    f1 = {v[0] for v in got["/thrust/f1"]["Scalars:scalars"]}
    assert f1 <= {float(v) for v in log.thrust[:, 0]} and len(f1) > 10
    assert f"{len(x)} states" in err and "0 refused, 0 undecodable" in err
    # Its layout shows every series it recorded (the pose and the status too).
    from fnmatch import fnmatch

    from tturt.viewer import recording

    plotted = [c for _, cs in recording.SERIES_VIEWS + recording.LIVE_SERIES_VIEWS for c in cs]
    series = [e for e in got if e.split("/")[1] in ("errors", "thrust", "tilt", "pose", "status")]
    assert {"/pose/x", "/status/mode", "/status/faults", "/errors/yaw"} <= set(series)
    assert all(any(fnmatch(e.lstrip("/"), c.replace("**", "*")) for c in plotted) for e in series), series


@pytest.mark.lcm
def test_tturt_sil_view_save_records_the_run_beside_it(tmp_path):
    """Run as a background job runs it, SIGINT ignored: the viewer was stopped by SIGINT,
    ran on until killed 30 s later, and wrote nothing; SIGTERM, which it handles, ends it."""
    import os
    import signal

    from tturt.vehicle.lcmlog import read_log

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "TTURT_DEBUG")}
    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "sil", "--lockstep", "--duration", "5", "--log",
                           str(tmp_path / "s.lcmlog"), "--view-save", str(tmp_path / "v.rrd"), "--quiet"],
                          capture_output=True, text=True, timeout=25, env=env,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert proc.returncode in (0, 3), proc.stderr
    assert "tturt view --live:" in proc.stderr and "0 refused" in proc.stderr
    log = read_log(tmp_path / "s.lcmlog")
    x = [v[0] for v in _read(tmp_path / "v.rrd")["/pose/x"]["Scalars:scalars"]]
    assert len(x) == len(log.state_t) and x == [float(v) for v in log.eta[:, 0]]  # every state, in order


@pytest.mark.lcm
def test_the_controllers_own_rollouts_reach_the_live_view_the_log_and_its_view(tmp_path):
    """tturt sil --view with the predictive policy: the controller publishes each
    evaluation (debug.publish_rollouts). They are the evaluations tturt.simulate's
    recording re-rolls (times, costs, the verdict, the paths' points) for the same run;
    the live recording and a view of the log show them, and the log's mode and faults."""
    import json

    import tturt
    from tturt.vehicle.lcmlog import export_csv, read_log
    from tturt.viewer import recording

    env = {k: v for k, v in __import__("os").environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "sil", "--lockstep", "--duration", "20",
                           "--tilt-duration", "2.5", "--no-setpoint-rate-limit", "--log", str(tmp_path / "s.lcmlog"),
                           "--json", str(tmp_path / "r.json"), "--view-save", str(tmp_path / "v.rrd"), "--quiet"],
                          capture_output=True, text=True, timeout=60, env=env)
    assert proc.returncode in (0, 3), proc.stderr
    log = read_log(tmp_path / "s.lcmlog")
    published = log.evaluations()
    spec = json.loads((tmp_path / "r.json").read_text())["spec"]
    rerolled = recording.predictive_evaluations(tturt.RunSpec(scenario=spec).run())
    assert len(published) == len(rerolled) >= 2
    for p, r in zip(published, rerolled):
        assert abs(p["t"] - r["t"]) < 1e-9 and p["switched"] == r["switched"]
        assert abs(p["switch_now_cost"] - r["switch_now_cost"]) < 1e-9 * r["switch_now_cost"]
        for branch in ("switch_now", "stay"):
            every = log.rollouts[0].every
            rows = list(range(0, len(r[branch]) - 1, every)) + [len(r[branch]) - 1]
            assert np.allclose(p[branch], r[branch][rows, :3], rtol=0, atol=1e-9), branch
    live = _read(tmp_path / "v.rrd")
    assert len(live["/world/rollouts"]["LineStrips3D:strips"]) == len(published)
    assert [v[0] for v in live["/rollouts/cost_stay"]["Scalars:scalars"]] == [e["stay_cost"] for e in published]
    # The log in tturt view: the same rollouts, and the controller's mode and faults.
    view = _tturt("view", tmp_path / "s.lcmlog", "--save", tmp_path / "l.rrd")
    assert view.returncode == 0, view.stderr
    got = _read(tmp_path / "l.rrd")
    assert len(got["/world/rollouts"]["LineStrips3D:strips"]) == len(published)
    mode = [v[0] for v in got["/status/mode"]["Scalars:scalars"]]
    assert len(mode) == len(got["/status/faults"]["Scalars:scalars"]) > 100
    status = tturt.msgs.controller_status_t
    assert status.MODE_ACTIVE in mode and mode[-1] == status.MODE_STOPPED  # its last word, on exit
    # And as CSV: one row per evaluation, each path a column of space-separated numbers.
    (tmp_path / "csv").mkdir()
    files = export_csv(tmp_path / "s.lcmlog", tmp_path / "csv")["files"]
    rows = (tmp_path / "csv" / "TTURT_ROLLOUTS.csv").read_text().splitlines()
    assert files["TTURT_ROLLOUTS"][1] == len(rows) - 1 == len(published)
    header, first = rows[0].split(","), rows[1].split(",")
    values = [float(v) for v in first[header.index("stay_path")].split()]
    assert np.allclose(np.reshape(values, (-1, 3)), published[0]["stay"], rtol=0, atol=0)


@pytest.fixture(scope="module")
def sil_log(tmp_path_factory):
    folder = tmp_path_factory.mktemp("mcap")
    proc = _tturt("sil", "--lockstep", "--duration", "4", "--switching-policy", "predictive", "--publish-rollouts",
                  "--log", folder / "s.lcmlog", "--quiet")
    assert proc.returncode in (0, 3), proc.stderr
    return folder / "s.lcmlog"


@pytest.mark.lcm
def test_a_log_exports_as_mcap_with_foxgloves_schemas(sil_log, tmp_path):
    """Read back with the mcap reader: the schemas, a message per state and per command,
    and the poses and thrusts of the log."""
    pytest.importorskip("mcap_protobuf", reason="the mcap extra: pip install '.[mcap]'")
    import json

    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    from tturt.vehicle.lcmlog import read_log

    out = tmp_path / "s.mcap"
    proc = _tturt("log", "export", sil_log, "--mcap", out)
    assert proc.returncode == 0, proc.stderr
    log = read_log(sil_log)
    with open(out, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        schemas = {s.name: s.encoding for s in summary.schemas.values()}
        counts = {c.topic: summary.statistics.channel_message_counts[i] for i, c in summary.channels.items()}
        poses = [d.pose.position for _, _, _, d in reader.iter_decoded_messages(topics=["/tturt/pose"])]
    assert {"foxglove.FrameTransform": "protobuf", "foxglove.PoseInFrame": "protobuf",
            "foxglove.JointStates": "protobuf", "foxglove.SceneUpdate": "protobuf",
            "tturt.vehicle_state_t": "jsonschema", "tturt.thrust_command_t": "jsonschema"}.items() <= schemas.items()
    assert counts["/tf"] == counts["/tturt/pose"] == counts["/tturt/state"] == log.counts["TTURT_STATE"]
    assert counts["/tturt/thrusters"] == counts["/tturt/thrust"] == log.counts["TTURT_THRUST"]
    np.testing.assert_array_equal([[p.x, p.y, p.z] for p in poses], log.eta[:, :3])
    with open(out, "rb") as f:
        first = next(m for _, c, m in make_reader(f).iter_messages(topics=["/tturt/thrust"]))
    assert json.loads(first.data)["thrust"] == [float(v) for v in log.thrust[0]]
    with open(out, "rb") as f:
        state = json.loads(next(m for _, c, m in make_reader(f).iter_messages(topics=["/tturt/state"])).data)
    assert state["source"] == log.plant_source() and state["vehicle_digest"] != 0
    # the controller's rollouts: one scene update per evaluation, its two paths as line strips
    assert counts["/tturt/rollouts"] == counts["/tturt/rollouts_t"] == log.counts["TTURT_ROLLOUTS"] > 0
    with open(out, "rb") as f:
        scene = next(d for _, _, _, d in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=["/tturt/rollouts"]))
    [entity] = scene.entities
    evaluation = log.rollouts[0]
    for line, path in zip(entity.lines, (evaluation.switch_now_path, evaluation.stay_path)):
        np.testing.assert_array_equal([[p.x, p.y, p.z] for p in line.points], np.reshape(path, (-1, 3)))
    thick = [line.thickness for line in entity.lines]
    assert (thick[0] > thick[1]) == bool(evaluation.switch_now)  # the branch taken is drawn wider


def test_mcap_export_refuses_a_log_of_other_channels_and_asks_for_an_output(tmp_path):
    pytest.importorskip("mcap_protobuf", reason="the mcap extra: pip install '.[mcap]'")
    other = _log_of_other_channels(tmp_path)
    proc = _tturt("log", "export", other, "--mcap", tmp_path / "o.mcap")
    assert proc.returncode == 2 and "no TTURT messages" in proc.stderr and "Traceback" not in proc.stderr
    proc = _tturt("log", "export", other)
    assert proc.returncode == 2 and "--csv DIR, --mcap FILE.mcap" in proc.stderr


def test_tturt_view_takes_one_run_of_a_sweep_or_a_map_by_its_key(tmp_path):
    import json

    proc = _tturt("sweep", "--durations", "1.5", "--variants", "pdsmc/predictive", "--t-end", "10",
                  "--out", tmp_path / "sweep", "--quiet")
    assert proc.returncode in (0, 3), proc.stderr
    proc = _tturt("view", tmp_path / "sweep", "--save", tmp_path / "s.rrd")
    assert proc.returncode == 2 and "pdsmc-predictive_1500ms" in proc.stderr and "--key" in proc.stderr
    proc = _tturt("view", tmp_path / "sweep", "--key", "pdsmc-predictive_1500ms", "--save", tmp_path / "s.rrd")
    assert proc.returncode == 0 and "1000 ticks" in proc.stderr, proc.stderr
    proc = _tturt("view", tmp_path / "sweep", "--key", "pd_1500ms", "--save", tmp_path / "t.rrd")
    assert proc.returncode == 2 and "no such run" in proc.stderr and not (tmp_path / "t.rrd").exists()
    proc = _tturt("map", "--starts", "1", "--durations", "0.6", "--switching-policies", "paper", "--t-end", "10",
                  "--out", tmp_path / "map", "--quiet")
    assert proc.returncode == 0, proc.stderr
    key = json.loads((tmp_path / "map" / "runs.jsonl").read_text().splitlines()[0])["key"]
    proc = _tturt("view", tmp_path / "map", "--key", key, "--save", tmp_path / "m.rrd")
    assert proc.returncode == 0 and "1000 ticks" in proc.stderr, proc.stderr


@pytest.mark.lcm
def test_tturt_view_replay_shows_the_replayed_commands_beside_the_logged_run(sil_log, tmp_path):
    """A lockstep log replays exactly: the replayed thrusts are the replay's, the differences 0."""
    from tturt.vehicle.replay import replay

    proc = _tturt("view", sil_log, "--replay", "--save", tmp_path / "r.rrd")
    assert proc.returncode == 0, proc.stderr
    expected = replay(sil_log)
    keep = ~expected.stop
    got = _read(tmp_path / "r.rrd")
    np.testing.assert_array_equal([v[0] for v in got["/replay/f2"]["Scalars:scalars"]],
                                  expected.replayed["thrust"][keep, 1])
    assert max(v[0] for v in got["/replay/difference"]["Scalars:scalars"]) <= 1e-9
    assert {v[0] for v in got["/replay/mismatch"]["Scalars:scalars"]} == {0.0}
    proc = _tturt("view", tmp_path / "r.rrd", "--replay", "--save", tmp_path / "x.rrd")
    assert proc.returncode == 2 and "is not one" in proc.stderr


def test_tturt_view_live_refuses_a_bad_key_file_before_recording(tmp_path):
    key = tmp_path / "bad.key"
    key.write_text("not a key\n")
    key.chmod(0o600)
    proc = _tturt("view", "--live", "--key-file", key, "--duration", "1", "--save", tmp_path / "x.rrd")
    assert proc.returncode == 2 and "--key-file" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and not (tmp_path / "x.rrd").exists()


@pytest.mark.lcm
@pytest.mark.parametrize("source", ["run", "live"])
def test_tturt_view_web_serves_the_viewer_where_it_says_and_stops_on_ctrl_c(tmp_path, source):
    """--web, with no display: the URL it prints serves rerun's web viewer page, connected to
    the run's gRPC server; Ctrl-C ends it in one line. (--live --web had failed at once: an
    AttributeError, the web viewer asked of the recording stream.)"""
    import os
    import re
    import select
    import signal
    import time
    import urllib.request

    assert _tturt("simulate", "--t-end", "2", "--out", tmp_path / "run", "--plot", "").returncode in (0, 3)
    port = _free_port()  # for the page
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    what = [str(tmp_path / "run")] if source == "run" else ["--live", "--lcm-url", unique_url()]
    proc = subprocess.Popen([sys.executable, "-m", "tturt.cli", "view", *what, "--web",
                             "--web-port", str(port)], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                            env=env)
    try:
        said, deadline = "", time.monotonic() + 60
        while "the web viewer is at" not in said and time.monotonic() < deadline and proc.poll() is None:
            if select.select([proc.stderr], [], [], 1.0)[0]:
                said += proc.stderr.readline()
        url = re.search(r"the web viewer is at (http://\S+)", said)
        assert url, said
        assert url.group(1).startswith(f"http://localhost:{port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A")
        page = urllib.request.urlopen(url.group(1), timeout=10).read().decode()
        assert "Rerun" in page and "<html" in page
    finally:
        proc.send_signal(signal.SIGINT)
        _, rest = proc.communicate(timeout=20)
    assert proc.returncode == 130 and rest.strip().splitlines()[-1].endswith("interrupted"), rest


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _relay(port: int, env) -> subprocess.Popen:
    """A rerun relay on `port`: what a viewer is to the SDK, without a window."""
    return subprocess.Popen([sys.executable, "-m", "rerun", "--serve-relay", "--port", str(port)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env={**env, "RUST_LOG": "off"},
                            start_new_session=True)


def _stop(process: subprocess.Popen) -> None:
    """Ends `process` and its children (rerun's launcher runs the viewer binary as one)."""
    import os
    import signal

    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
    process.wait(timeout=10)


@pytest.mark.parametrize("args", [("view", "--live", "--duration", "1"), ("view", "RUN")])
def test_without_a_display_the_viewer_is_refused_in_one_line_naming_web_and_save(tmp_path, args):
    """No DISPLAY, no WAYLAND_DISPLAY and no viewer on the port: it used to spawn a viewer
    that could not open, wait, and end in a 10 s gRPC timeout and a RuntimeError."""
    assert _tturt("simulate", "--t-end", "1", "--out", tmp_path / "run", "--plot", "").returncode in (0, 3)
    args = [tmp_path / "run" if a == "RUN" else a for a in args]
    proc = _tturt(*args, "--viewer-port", _free_port())
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().splitlines() == ["tturt: error: no display to open the viewer on (DISPLAY and "
                                                "WAYLAND_DISPLAY are unset): --web serves it to a browser, --save "
                                                "FILE.rrd writes the recording"]


@pytest.mark.lcm
def test_a_closed_viewer_ends_the_live_view_cleanly(tmp_path):
    """A rerun relay stands for the viewer on its port (no display needed): the live view
    streams to it; once it is gone the view ends within a second or two, exit 0, one
    line saying so, and none of rerun's connection errors."""
    import os
    import select
    import time

    port = _free_port()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    relay = _relay(port, env)
    view = None
    try:
        from tturt.cli.view import _listening

        deadline = time.monotonic() + 30
        while not _listening(port) and time.monotonic() < deadline:
            time.sleep(0.1)
        view = subprocess.Popen([sys.executable, "-m", "tturt.cli", "view", "--live", "--viewer-port", str(port),
                                 "--lcm-url", unique_url(), "--duration", "60"], stderr=subprocess.PIPE,
                                stdout=subprocess.DEVNULL, text=True, env=env)
        assert select.select([view.stderr], [], [], 30)[0] and "listening on" in view.stderr.readline()
        assert view.poll() is None  # streaming to the relay
        _stop(relay)
        closed = time.monotonic()
        _, rest = view.communicate(timeout=20)
        assert time.monotonic() - closed < 3.0
    finally:
        _stop(relay)
        if view is not None and view.poll() is None:
            view.kill()
            view.communicate()
    assert view.returncode == 0, rest
    lines = rest.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tturt view --live: the viewer was closed; 0 states"), rest


def test_a_run_goes_to_the_viewer_already_listening_on_the_port(tmp_path):
    """No display needed when a viewer (here a rerun relay) already listens: the run is sent
    and handed over, exit 0, nothing said."""
    import os
    import time

    from tturt.cli.view import _listening

    assert _tturt("simulate", "--t-end", "1", "--out", tmp_path / "run", "--plot", "").returncode in (0, 3)
    port = _free_port()
    relay = _relay(port, os.environ)
    try:
        deadline = time.monotonic() + 30
        while not _listening(port) and time.monotonic() < deadline:
            time.sleep(0.1)
        proc = _tturt("view", tmp_path / "run", "--viewer-port", port)
    finally:
        _stop(relay)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


@pytest.mark.lcm
def test_the_live_view_shows_what_arrived_before_it_was_told_to_stop(tmp_path):
    """What waits in the bus when the view stops (tturt sil --view's SIGTERM, the end of
    --duration) is still logged. It was dropped: a loaded machine lost a SIL's last
    evaluation that way."""
    import time

    import rerun as rr

    from tturt import _node
    from tturt.vehicle.daemons import LcmBus
    from tturt.viewer.live import LiveView

    url = unique_url()
    stream = rr.RecordingStream("tturt")
    stream.save(str(tmp_path / "v.rrd"))
    rr.set_thread_local_data_recording(stream)
    view = LiveView(rr, url)
    sender = LcmBus(url)
    for k in range(50):
        sender.publish("TTURT_STATE", _node.encode_vehicle_state(1000 * (k + 1), np.zeros(6), np.zeros(6), 0.0))
    time.sleep(0.5)  # all in the listener's queue, none handled yet
    counts = view.run(0.0)  # told to stop at once
    rr.set_thread_local_data_recording(None)
    stream.flush()
    assert counts["states"] == 50
