"""Bad invocations of `tturt`, `tturt-sim` and `tturt-controller` (issue 8): each gives
exit 2 (bad input) or 3 (not converged), exactly one line on stderr, and no traceback,
quickly, because the checks come before any long work."""
from __future__ import annotations

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

from tturt.vehicle.daemons import executable

TIMEOUT = 60  # s, per invocation: none of them runs long
pytestmark = pytest.mark.slow  # a module fixture runs every invocation as a process


def _cases(tmp):
    garbage = tmp / "garbage.lcm"
    garbage.write_bytes(b"not an lcm log\n" * 10)
    folder = tmp / "folder"
    folder.mkdir()
    none = ("--plot", "")
    not_utf8 = tmp / "bin.yaml"
    not_utf8.write_bytes(b"\xff\xfe\x00")
    sim, ctl = str(executable("tturt-sim")), str(executable("tturt-controller"))
    tturt = [sys.executable, "-m", "tturt.cli"]
    cases = [
        # (name, argv, expected exit code, a piece of the stderr line)
        ("json-missing-folder", [*tturt, "simulate", "--json", "/nonexistent/x.json"], 2, "/nonexistent"),
        ("plot-missing-folder", [*tturt, "simulate", "--plot", "/nonexistent/dir/x.png"], 2, "/nonexistent/dir"),
        ("plot-a-folder", [*tturt, "simulate", "--plot", "."], 2, "is a folder"),
        ("plot-trailing-slash", [*tturt, "simulate", "--plot", f"{folder}/"], 2, "is a folder"),
        ("write-spec-folder", [*tturt, "simulate", "--write-spec", str(folder), *none], 2, "is a folder"),
        ("spec-missing", [*tturt, "simulate", "--spec", "/nonexistent/run.json", *none], 2, "run.json"),
        ("record-too-large", [*tturt, "simulate", "--t-end", "4e5", *none], 2, "MiB"),
        ("record-every-0-with-plot", [*tturt, "simulate", "--record-every", "0"], 2, "--record-every 0"),
        ("record-every-negative", [*tturt, "simulate", "--record-every", "-1", *none], 2, "record"),
        ("t-end-negative", [*tturt, "simulate", "--t-end", "-1", *none], 2, "--t-end"),
        ("thrust-lag-negative", [*tturt, "simulate", "--thrust-lag", "-1", *none], 2, "--thrust-lag"),
        ("failed-thruster-index", [*tturt, "simulate", "--failed-thrusters", "7", *none], 2, "0..3"),
        ("failed-alias-bad-index", [*tturt, "simulate", "--failed", "5", *none], 2, "0..3"),
        ("angle-in-radians-for-degrees", [*tturt, "simulate", "--eta0", "0", "0", "0", "30", "0", "3000", *none],
         2, "degrees"),
        ("position-over-1-km", [*tturt, "simulate", "--eta-d", "5000", "0", "0", "0", "0", "0", *none], 2, "metres"),
        ("unknown-controller", [*tturt, "simulate", "--controller", "pid"], 2, "--help"),
        ("not-converged", [*tturt, "simulate", "--tilt-duration", "1.5", "--t-end", "20", *none], 3,
         "not converged"),
        ("no-command", [*tturt], 2, "--help"),
        ("unknown-preset", [*tturt, "simulate", "--preset", "murky", *none], 2, "unknown preset 'murky'"),
        ("unknown-water", [*tturt, "simulate", "--water", "murky", *none], 2, "--water"),
        ("negative-observer", [*tturt, "simulate", "--law-term", "observer_bandwidth=-1", *none], 2,
         "law_terms.observer_bandwidth"),
        ("unknown-law-term", [*tturt, "simulate", "--law-term", "integral=1", *none], 2, "unknown law term"),
        ("law-term-not-a-number", [*tturt, "simulate", "--law-term", "integral_rate=fast", *none], 2,
         "expects a number"),
        ("sil-unknown-preset", [*tturt, "sil", "--preset", "murky", "--quiet"], 2, "unknown preset 'murky'"),
        ("tune-unknown-preset", [*tturt, "tune", "--preset", "murky", "--quiet"], 2, "unknown preset 'murky'"),
        ("sweep-out-a-file", [*tturt, "sweep", "--out", "/etc/passwd", "--quiet"], 2, "not a folder"),
        ("sweep-too-long", [*tturt, "sweep", "--t-end", "5e4", "--quiet"], 2, "MiB"),
        ("sweep-negative-duration", [*tturt, "sweep", "--durations", "-0.3", "--quiet"], 2, "tilt_duration"),
        ("sweep-failed-thruster", [*tturt, "sweep", "--failed-thrusters", "9", "--quiet"], 2, "0..3"),
        ("sweep-body-wrench-short", [*tturt, "sweep", "--body-wrench", "1", "2"], 2, "--body-wrench"),
        ("spy-no-display", [*tturt, "spy"], 2, "DISPLAY"),
        ("log-plot-folder", [*tturt, "log", "plot", "."], 2, "is a folder"),
        ("log-plot-missing", [*tturt, "log", "plot", "/nonexistent/run.lcm"], 2, "no such file"),
        ("log-plot-garbage", [*tturt, "log", "plot", str(garbage), "--out", str(tmp / "g.png")], 2, "garbage.lcm"),
        ("sil-plot-without-log", [*tturt, "sil", "--plot", "x.png"], 2, "--log"),
        ("sil-negative-duration", [*tturt, "sil", "--duration", "-1", "--quiet"], 2, "duration"),
        ("sil-json-missing-folder", [*tturt, "sil", "--json", "/nonexistent/r.json", "--quiet"], 2, "/nonexistent"),
        ("sil-failed-thruster", [*tturt, "sil", "--failed-thrusters", "4", "--quiet"], 2, "0..3"),
        ("sil-thrust-lag-negative", [*tturt, "sil", "--thrust-lag", "-1", "--quiet"], 2, "thrust_time_constant"),
        ("map-negative-duration", [*tturt, "map", "--durations", "0.3", "-1", "--quiet"], 2, "tilt duration"),
        ("tune-negative-duration", [*tturt, "tune", "--durations", "-1", "--quiet"], 2, "durations"),
        ("sim-vehicle-unknown", [sim, "--vehicle", "nope"], 2, "no shipped vehicle 'nope'; choose one of tturt, "),
        ("controller-vehicle-unknown", [ctl, "--vehicle", "nope", "--print-config"], 2,
         "no shipped vehicle 'nope'; choose one of tturt, "),
        ("sweep-option-prefix", [*tturt, "sweep", "--duration", "0.3"], 2, "unrecognized arguments: --duration"),
        ("simulate-option-prefix", [*tturt, "simulate", "--tilt", "0.3"], 2, "unrecognized arguments: --tilt"),
        ("sim-duration-negative", [sim, "--duration", "-1"], 2, "--duration"),
        ("sim-duration-zero", [sim, "--duration", "0"], 2, "--duration"),
        ("sim-duration-text", [sim, "--duration", "soon"], 2, "--duration"),
        ("sim-angle-too-large", [sim, "--eta0", "0.3", "-0.3", "0", "30", "0", "3000"], 2, "degrees"),
        ("sim-position-too-large", [sim, "--eta0", "2000", "0", "0", "0", "0", "0"], 2, "metres"),
        ("sim-failed-thruster", [sim, "--failed-thrusters", "0", "5"], 2, "0..3"),
        ("sim-unknown-option", [sim, "--failed", "0"], 2, "--failed"),
        ("sim-noise-angle-in-radians?", [sim, "--eta-noise", "0.01", "1000"], 2, "degrees"),
        ("noise-needs-two-numbers", [*tturt, "simulate", "--eta-noise", "0.01"], 2, "--eta-noise"),
        ("noise-negative", [*tturt, "simulate", "--nu-noise", "0.01", "-1", *none], 2, "--nu-noise"),
        ("sim-step-zero", [sim, "--step", "0"], 2, "--step"),
        ("sim-thrust-lag-negative", [sim, "--thrust-lag", "-1"], 2, "--thrust-lag: must be >= 0, got -1"),
        ("sim-sensor-rate-zero", [sim, "--sensor-rate", "0"], 2, "--sensor-rate"),
        ("controller-unknown-option", [ctl, "--bogus"], 2, "--bogus"),
        ("controller-rate-zero", [ctl, "--rate", "0", "--no-realtime"], 2, "rate"),
        ("controller-missing-config", [ctl, "--config", "/nonexistent/c.yaml", "--no-realtime"], 2, "c.yaml"),
        ("controller-unknown-law", [ctl, "--controller", "pid", "--no-realtime"], 2, "pid"),
        ("controller-tilt-negative", [ctl, "--tilt-duration", "-1", "--no-realtime"], 2, "tilt_duration"),
        # Scenario files that are not text, folders (fresh-clone review)
        ("scenario-not-utf8", [*tturt, "simulate", "--scenario", str(not_utf8), *none], 2,
         "bin.yaml: not UTF-8 text (byte 0xff at position 0)"),
        ("sweep-scenario-not-utf8", [*tturt, "sweep", "--scenario", str(not_utf8), "--quiet"], 2, "bin.yaml: not UTF-8"),
        ("map-scenario-not-utf8", [*tturt, "map", "--scenario", str(not_utf8), "--quiet"], 2, "bin.yaml: not UTF-8"),
        ("scenario-a-folder", [*tturt, "simulate", "--scenario", str(folder), *none], 2,
         "folder: is a folder, not a scenario file"),
        ("scenario-a-folder-no-slash", [*tturt, "simulate", "--scenario", "folder", *none], 2, "is a folder"),
        ("map-scenario-a-folder", [*tturt, "map", "--scenario", str(folder), "--quiet"], 2, "is a folder"),
        # Milliseconds for seconds: the option named, the unit said
        ("tilt-duration-in-ms", [*tturt, "simulate", "--tilt-duration", "900", *none], 2,
         "--tilt-duration 900: 900 s is over 60 s; durations are in seconds (0.9 for 900 ms)"),
        ("sweep-durations-in-ms", [*tturt, "sweep", "--durations", "0.3", "900", "--quiet"], 2,
         "--durations 900: 900 s is over 60 s; durations are in seconds"),
        ("map-durations-in-ms", [*tturt, "map", "--durations", "900", "--quiet"], 2, "--durations 900: 900 s"),
        ("tune-durations-in-ms", [*tturt, "tune", "--durations", "900", "--quiet"], 2, "--durations 900: 900 s"),
        ("sil-tilt-duration-in-ms", [*tturt, "sil", "--tilt-duration", "900", "--quiet"], 2,
         "--tilt-duration 900: 900 s"),
        # A typo in a subcommand's option: that subcommand's --help
        ("simulate-option-typo", [*tturt, "simulate", "--tilt-duraton", "1"], 2,
         "tturt simulate: error: unrecognized arguments: --tilt-duraton 1 (see tturt simulate --help)"),
        ("sweep-option-typo", [*tturt, "sweep", "--durationz", "1"], 2, "(see tturt sweep --help)"),
        ("map-option-typo", [*tturt, "map", "--startz", "1"], 2, "(see tturt map --help)"),
        ("tune-option-typo", [*tturt, "tune", "--bogus"], 2, "(see tturt tune --help)"),
        ("sil-option-typo", [*tturt, "sil", "--bogus"], 2, "(see tturt sil --help)"),
        ("replay-option-typo", [*tturt, "replay", str(garbage), "--bogus"], 2, "(see tturt replay --help)"),
        ("log-plot-option-typo", [*tturt, "log", "plot", str(garbage), "--bogus"], 2, "(see tturt log plot --help)"),
        ("key-new-option-typo", [*tturt, "key", "new", "k", "--bogus"], 2, "(see tturt key new --help)"),
        ("config-option-typo", [*tturt, "config", "check", str(not_utf8), "--bogus"], 2, "(see tturt config check"),
        ("spy-option-typo", [*tturt, "spy", "--bogus"], 2, "(see tturt spy --help)"),
        # A key file's name that is a folder's
        ("key-new-empty-name", [*tturt, "key", "new", ""], 2, "'': is a folder, not a key file"),
        ("key-new-dot-slash", [*tturt, "key", "new", "./"], 2, "./: is a folder, not a key file"),
        ("key-new-a-folder", [*tturt, "key", "new", str(folder)], 2, "folder: is a folder"),
    ]
    return cases


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cli_errors")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "TTURT_DEBUG")}
    cases = _cases(tmp)

    def run(case):
        name, argv, _, _ = case
        return name, subprocess.run(argv, capture_output=True, text=True, timeout=TIMEOUT, cwd=tmp, env=env)

    with ThreadPoolExecutor(max_workers=4) as pool:  # about 0.5 s each, mostly the interpreter's start
        results = dict(pool.map(run, cases))
    return {name: (results[name], code, piece) for name, _, code, piece in cases}


def test_there_are_at_least_30_across_the_three_programs(tmp_path):
    cases = _cases(tmp_path)
    assert len(cases) >= 30
    programs = {os.path.basename(argv[0]) if "tturt.cli" not in argv else "tturt" for _, argv, _, _ in cases}
    assert programs == {"tturt", "tturt-sim", "tturt-controller"}


@pytest.mark.slow
def test_every_bad_invocation_is_one_line_and_its_exit_code(outcomes):
    problems = []
    for name, (proc, code, piece) in outcomes.items():
        lines = proc.stderr.splitlines()
        if proc.returncode != code:
            problems.append(f"{name}: exit {proc.returncode}, expected {code}: {proc.stderr[-300:]!r}")
        elif len(lines) != 1:
            problems.append(f"{name}: {len(lines)} lines on stderr: {proc.stderr[-300:]!r}")
        elif piece not in lines[0]:
            problems.append(f"{name}: {piece!r} not in {lines[0]!r}")
        if "Traceback" in proc.stdout + proc.stderr or "Exception ignored" in proc.stderr:
            problems.append(f"{name}: a traceback: {proc.stderr[-300:]!r}")
    assert not problems, "\n".join(problems)


def test_nothing_was_written_for_a_refused_plot(outcomes, tmp_path_factory):
    proc, _, _ = outcomes["plot-a-folder"]
    assert proc.returncode == 2
    assert not any(p.name == ".png" for p in tmp_path_factory.getbasetemp().rglob(".png"))


def test_a_closed_pipe_ends_quietly():
    """`tturt sweep | head`: the reader has gone before the table is written."""
    read, write = os.pipe()
    os.close(read)  # every write now fails with EPIPE
    try:
        proc = subprocess.run([sys.executable, "-m", "tturt.cli", "simulate", "--t-end", "11", "--plot", ""],
                              stdout=write, stderr=subprocess.PIPE, text=True, timeout=TIMEOUT)
    finally:
        os.close(write)
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
    assert proc.stderr.strip() == "" or len(proc.stderr.splitlines()) == 1


def test_version_and_defaults_in_help():
    from tturt import __version__

    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "--version"], capture_output=True, text=True,
                          timeout=TIMEOUT)
    assert proc.returncode == 0 and proc.stdout.strip() == f"tturt {__version__}"
    from tturt import cli

    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction").choices
    simulate = " ".join(sub["simulate"].format_help().split())
    for text in ("default: 0.6", "default: 60", "default: 0.01", "default: sigmoid", "default: pdsmc",
                 "default: inf", "default: 0)", "exit codes", "m and degrees"):
        assert text in simulate, text
    sweep = " ".join(sub["sweep"].format_help().split())
    for option in ("--body-wrench", "--current", "--cg-offset", "--max-thrust", "--thrust-lag",
                   "--failed-thrusters", "--eta-noise"):
        assert option in sweep, option


def test_sweep_takes_the_disturbance_and_thruster_options():
    from tturt import cli

    args = cli.build_parser().parse_args(["sweep", "--failed-thrusters", "1", "--body-wrench", "1", "0", "0", "0",
                                          "0", "0", "--thrust-lag", "0.05", "--max-thrust", "40",
                                          "--eta-noise", "0.01", "180"])
    assert cli.plant_options_from_args(args) == {"failed_thrusters": [1], "body_wrench": [1, 0, 0, 0, 0, 0],
                                                 "thrust_time_constant": 0.05, "max_thrust": 40.0,
                                                 "eta_noise_std": [0.01] * 3 + [pytest.approx(3.141592653589793)] * 3}


def test_python_errors_name_the_python_argument():
    import tturt

    with pytest.raises(ValueError, match=r"^thrust_time_constant must be a finite number >= 0, got -1$"):
        tturt.simulate([0] * 6, [0] * 6, thrust_time_constant=-1)
    with pytest.raises(ValueError, match=r"got -3$"):
        tturt.simulate([0] * 6, [0] * 6, tilt_duration=-3.0)
    with pytest.raises(ValueError, match="failed_thrusters"):
        tturt.simulate([0] * 6, [0] * 6, failed_thrusters=2)


def test_the_simulator_is_off_the_vehicles_bus_by_default():
    proc = subprocess.run([str(executable("tturt-sim")), "--help"], capture_output=True, text=True, timeout=TIMEOUT)
    assert proc.returncode == 0
    assert "default udpm://239.255.76.67:7668?ttl=0" in proc.stdout and "m and degrees" in proc.stdout


def test_each_sil_run_gets_a_port_of_its_own():
    from tturt.vehicle.sil import SIL_PORTS, SilOptions, private_sil_url

    urls = {private_sil_url() for _ in range(20)}
    assert len(urls) > 1
    for url in urls:
        port = int(url.split(":")[2].split("?")[0])
        assert port in SIL_PORTS and port != 7667
    assert SilOptions().lcm_url is None  # chosen per run


def test_sil_passes_the_plant_options_to_the_simulator_in_its_scenario():
    import math

    from tturt import _core, cli
    from tturt.vehicle.sil import SilOptions

    args = cli.build_parser().parse_args(["sil", "--failed-thrusters", "0", "2", "--current", "0.1", "0", "0",
                                          "--thrust-lag", "0.05", "--eta-noise", "0.01", "0.5"])
    options = SilOptions(plant=cli.plant_options_from_args(args))
    scenario_text, _, _ = options.scenario_files()
    plant = _core.Scenario.from_yaml(scenario_text).plant_params()  # what tturt-sim --config reads
    assert plant.thrusters.failed == [True, False, True, False]
    assert list(plant.disturbance.current_ned) == [0.1, 0.0, 0.0] and plant.thrusters.time_constant == 0.05
    noise = _core.Scenario.from_yaml(scenario_text).simulation.noise
    assert list(noise.eta_std) == [0.01] * 3 + [math.radians(0.5)] * 3


def test_a_long_single_run_shows_its_progress(monkeypatch, capsys):
    import tturt
    from tturt import _core
    from tturt.cli import simulate as cli

    monkeypatch.setattr(cli, "LONG_RUN_NOTE", 0.0)
    spec = tturt.RunSpec(t_end=3000.0)  # 300,000 ticks: the core reports every PROGRESS_TICKS
    progress = cli._long_run_progress(spec)
    result = spec.run(record_every=0, progress=progress)
    progress.bar.close()
    assert progress.bar.n == 3 * _core.PROGRESS_TICKS and result.converged
    assert "simulate (about " in capsys.readouterr().err
    assert cli._long_run_progress(tturt.RunSpec(t_end=5.0)) is None  # short: no bar


def test_a_progress_callback_can_stop_a_run():
    import tturt

    calls = []

    def stop(done, total):
        calls.append((done, total))
        return False

    with pytest.raises(RuntimeError, match="stopped by its progress callback"):
        tturt.simulate(t_end=3000.0, eta0=[0.1] * 6, eta_d=[0] * 6, progress=stop, record_every=0)
    assert calls == [(100000, 300000)]

    def interrupt(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        tturt.simulate(t_end=3000.0, eta0=[0.1] * 6, eta_d=[0] * 6, progress=interrupt, record_every=0)
    with pytest.raises(ValueError, match="progress must be callable"):
        tturt.simulate(t_end=1.0, eta0=[0.1] * 6, eta_d=[0] * 6, progress=3)
