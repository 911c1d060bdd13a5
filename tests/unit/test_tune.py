"""`tturt tune` (tturt.studies.tuning): the closed-loop method and the paper's method on tiny
budgets, the gains file and the daemon's YAML gains snippet (--yaml), Ctrl-C keeping the
best so far, and bad input. (The full runs and their numbers: README, tturt tune --help.)"""
import argparse
import json
import math
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import tturt
from tturt import _node
from tturt.studies import tuning
from tturt.cli import tune as cli_tune
from tturt.vehicle.daemons import executable

pytest.importorskip("scipy", reason="tturt tune needs scipy")

SIM = tturt.SCENARIOS["simulation"]
TINY = ["--starts", "1", "--durations", "1.5", "--t-end", "20", "--validation-starts", "2", "--quiet"]


def parse(argv):
    parser = argparse.ArgumentParser(prog="tturt")
    cli_tune.add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(["tune", *argv])


def run(argv, **kwargs) -> int:
    args = parse(argv)
    return args.func(args, **kwargs)


SHIPPED = Path(__file__).resolve().parents[2] / "config" / "controller.yaml"


def gains_block(text):
    """(start, end) of the `  gains:` block under `controller:` of a configuration's text:
    its line and every deeper-indented line after it."""
    start = text.index("\n  gains:\n") + 1
    end = start + len("  gains:\n")
    while end < len(text) and text.startswith("    ", end):
        end = text.index("\n", end) + 1
    return start, end


def daemon_gains(config) -> dict:
    """Every gain as the daemon holds it: the lists of its printed configuration
    (written shortest-round-trip, so float() gives the values exactly)."""
    printed = _node.format_controller_config(config)
    start, end = gains_block(printed)
    gains = {}
    for line in printed[start:end].splitlines()[1:]:
        if not line.lstrip().startswith("#"):
            name, values = line.strip().split(": ", 1)
            gains[name] = [float(v) for v in values.strip("[]").split(", ")]
    return gains


@pytest.fixture(scope="module")
def closed_loop(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tune")
    out, snippet = folder / "gains.json", folder / "gains.yaml"
    code = run(["--out", str(out), "--yaml", str(snippet), "--max-evaluations", "25", *TINY])
    return code, json.loads(out.read_text()), out, snippet


def test_the_closed_loop_method_writes_gains_that_simulate_reads_and_that_do_not_worsen_the_objective(closed_loop):
    code, document, out, _ = closed_loop
    assert code == 0
    assert document["method"] == "closed-loop" and document["tturt_version"] == tturt.__version__
    assert document["settings"]["tune"] == ["kp", "kd", "p"] and document["evaluations"] <= 25
    assert set(document["gains"]) == {"kp", "kd", "p", "lambda", "a"}
    assert document["gains"]["lambda"] == tuning.table1()["lambda"]  # not tuned by default
    train = document["objective"]["train"]
    assert train["runs"] == 2 and train["policy"] == "rate-gate"
    assert train["tuned"]["objective"] <= train["table1"]["objective"]
    assert train["tuned"]["objective"] < train["table1"]["objective"]  # 25 evaluations do find better
    # the file is a gains source for simulate (and so for the sweep and the map)
    from_file = tturt.simulate(SIM.eta0, SIM.eta_d, gains=str(out), t_end=5.0)
    from_mapping = tturt.simulate(SIM.eta0, SIM.eta_d, gains=document["gains"], t_end=5.0)
    np.testing.assert_array_equal(from_file.eta, from_mapping.eta)
    assert tuning.eq18_margins(document["gains"]).min() > 0.0


def test_the_result_is_scored_on_held_out_starts_beside_table1(closed_loop):
    _, document, _, _ = closed_loop
    validation = document["objective"]["validation"]
    assert list(validation) == ["rate-gate"]
    rep = validation["rate-gate"]
    assert rep["runs"] == 2 and rep["table1"]["runs"] == 2
    for name in ("table1", "tuned"):
        assert math.isfinite(rep[name]["objective"]) and 0 <= rep[name]["converged"] <= 2
    # held out: none of the validation starts is a training start
    settings = tuning.TuneSettings(starts=1, validation_starts=2, durations=(1.5,), t_end=20.0).check()
    train = {s.eta0 for s in tuning.training_specs(settings)}
    assert not train & {s.eta0 for s in tuning.validation_specs(settings, "rate-gate")}


def test_the_yaml_snippet_is_the_daemons_gains_with_the_same_gains(closed_loop):
    _, document, _, snippet = closed_loop
    text = snippet.read_text()
    assert "\ncontroller:\n  gains:\n" in text and "tturt tune --method closed-loop" in text
    config = _node.parse_controller_config(text, str(snippet))  # the daemon's own parser
    np.testing.assert_array_equal(config.kp, document["gains"]["kp"])
    assert daemon_gains(config) == document["gains"]  # every gain, exactly
    # the rest of the configuration is the default
    start, end = gains_block(_node.format_controller_config(config))
    default = _node.format_controller_config(_node.default_controller_config())
    d_start, d_end = gains_block(default)
    assert _node.format_controller_config(config)[:start] == default[:d_start]
    assert _node.format_controller_config(config)[end:] == default[d_end:]
    # and its gains: block pasted over the shipped configuration's
    shipped = SHIPPED.read_text()
    start, end = gains_block(shipped)
    block = text[text.index("  gains:\n"):]
    merged = _node.parse_controller_config(shipped[:start] + block + shipped[end:], "merged.yaml")
    assert daemon_gains(merged) == document["gains"]
    assert daemon_gains(_node.parse_controller_config(shipped)) == tuning.table1() != document["gains"]


@pytest.mark.slow
def test_the_yaml_snippet_round_trips_every_number_exactly(tmp_path):
    # per-DOF factors with long decimal expansions; the same for kd and lambda keeps eq. 18
    factors = [1 / 3, 2 / 3, 0.1 + 0.2, math.pi / 7, 1 + 2 ** -52, 123456.789e-5]
    gains = {name: [v * f for v, f in zip(values, factors)] for name, values in tuning.table1().items()}
    text = tuning.yaml_gains(gains, "a comment\n\non three lines")
    assert text.startswith("# a comment\n#\n# on three lines\n")
    config = _node.parse_controller_config(text, "snippet.yaml")
    assert daemon_gains(config) == gains
    for name in tuning.GAIN_NAMES:  # repr(): the shortest text that reads back to the same float
        assert f"    {name}: [{', '.join(repr(float(v)) for v in gains[name])}]\n" in text
    # the executable reads it as a configuration of its own
    path = tmp_path / "snippet.yaml"
    path.write_text(text)
    proc = subprocess.run([str(executable("tturt-controller")), "--config", str(path), "--print-config"],
                          capture_output=True, text=True, timeout=30, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr
    assert daemon_gains(_node.parse_controller_config(proc.stdout, "printed.yaml")) == gains


def test_ctrl_c_keeps_the_best_gains_so_far(tmp_path, capsys):
    out = tmp_path / "gains.json"
    seen = []

    def hook(evaluations, value):
        seen.append(value)
        if evaluations == 6:
            raise KeyboardInterrupt

    code = run(["--out", str(out), "--max-evaluations", "1000", *TINY[:-1]], hook=hook)
    assert code == 130
    document = json.loads(out.read_text())
    assert document["interrupted"] and document["evaluations"] == 6
    assert document["objective"]["train"]["tuned"]["objective"] == pytest.approx(min(seen))
    assert document["objective"]["validation"] is None
    err = capsys.readouterr().err
    assert "interrupted" in err and "best gains so far" in err and str(out) in err
    tturt.simulate(SIM.eta0, SIM.eta_d, gains=str(out), t_end=1.0)


@pytest.mark.slow
def test_sigint_during_tuning_writes_the_best_so_far_and_exits_130(tmp_path):
    """A search of about a minute (hundreds of evaluations of 14 runs of 60 s), so that the
    signal lands in it however late this process reads the first progress line on a
    loaded machine (with 3 runs of 20 s, Powell once finished in 4 s before it did)."""
    out = tmp_path / "gains.json"
    proc = subprocess.Popen([sys.executable, "-m", "tturt.cli", "tune", "--out", str(out), "--max-evaluations", "100000",
                             "--starts", "6", "--durations", "1.5", "3", "--t-end", "60", "--validation-starts", "2"],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        lines = []
        for line in proc.stderr:  # progress: the first improvement is Table 1's evaluation
            lines.append(line)
            if "best objective" in line:
                break
        proc.send_signal(signal.SIGINT)
        stdout, rest = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 130, "".join(lines) + rest
    assert "wrote the best gains so far" in rest
    document = json.loads(out.read_text())
    assert document["interrupted"] and document["evaluations"] >= 1
    tturt.simulate(SIM.eta0, SIM.eta_d, gains=str(out), t_end=1.0)


def test_tuning_on_a_dask_scheduler_gives_what_threads_give(tmp_path):
    distributed = pytest.importorskip("distributed")
    argv = ["--max-evaluations", "4", *TINY]
    assert run(["--out", str(tmp_path / "threads.json"), *argv]) == 0
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        assert run(["--out", str(tmp_path / "dask.json"), "--scheduler", cluster.scheduler_address, *argv]) == 0
    threads, dask = (json.loads((tmp_path / f"{name}.json").read_text()) for name in ("threads", "dask"))
    assert dask["gains"] == threads["gains"] and dask["objective"] == threads["objective"]


# --- the paper's method ---------------------------------------------------------------

def test_the_subsystem_rollout_is_the_cores_closed_loop_held_in_one_configuration():
    # horizontal: the full model keeps z, roll, pitch at rest by itself, so the core's closed loop
    # that never leaves the horizontal configuration is the same step response
    eta0 = np.array(SIM.eta_d)
    eta0[[0, 1, 5]] = np.array(SIM.eta0)[[0, 1, 5]]
    core = tturt.simulate(eta0, SIM.eta_d, t_end=10.0, switching_policy="rate-gate", policy_options={"deadband": 1e9})
    assert core.switches == 0
    response, t, e = tuning.step_response("horizontal", tuning.table1(), duration=10.0, record=True)
    np.testing.assert_allclose(e, (np.array(SIM.eta_d) - core.eta)[:, [0, 1, 5]], atol=1e-12)
    assert response.itae == pytest.approx(float(np.sum(core.t * core.dimless.sum(axis=1)) * 0.01), rel=1e-9)
    # vertical: x, y, yaw held; z, roll and pitch move, the law is the core's
    response, t, e = tuning.step_response("vertical", tuning.table1(), duration=10.0, record=True)
    assert not response.diverged and np.all(np.abs(e[-1]) < 0.1 * np.abs(e[0])) and response.max_thrust > 0


@pytest.mark.slow
def test_the_paper_method_respects_its_constraints_on_a_tiny_budget(tmp_path):
    out = tmp_path / "paper.json"
    code = run(["--method", "paper", "--out", str(out), "--max-evaluations", "40", "--step-time", "10", *TINY])
    assert code == 0
    document = json.loads(out.read_text())
    assert document["method"] == "paper" and document["settings"]["tune"] == list(tuning.GAIN_NAMES)
    gains = document["gains"]
    assert tuning.eq18_margins(gains).min() > 0.0  # Q positive definite
    for subsystem, rep in document["objective"]["subsystems"].items():
        assert rep["rollouts"] <= 40
        assert rep["tuned"]["itae"] <= rep["table1"]["itae"]
        assert max(rep["tuned"]["overshoot"].values()) <= tuning.MAX_OVERSHOOT
        assert rep["tuned"]["max_thrust"] <= 60.0
        assert min(rep["tuned"]["eq18_margin"].values()) > 0.0
        response = tuning.step_response(subsystem, gains, duration=10.0)  # the file's gains, rerun
        assert response.itae == pytest.approx(rep["tuned"]["itae"])
        assert max(response.overshoot) <= tuning.MAX_OVERSHOOT and response.max_thrust <= 60.0
    # and in the switching closed loop, scored like the closed-loop method's result
    assert document["objective"]["train"]["tuned"]["runs"] == 2
    assert "rate-gate" in document["objective"]["validation"]
    tturt.simulate(SIM.eta0, SIM.eta_d, gains=str(out), t_end=1.0)


def test_ctrl_c_during_the_paper_method_keeps_the_best_feasible_gains_so_far(tmp_path, capsys):
    out = tmp_path / "paper.json"

    def hook(rollouts, itae):
        if rollouts == 25:  # in the horizontal subsystem: the vertical keeps Table 1
            raise KeyboardInterrupt

    code = run(["--method", "paper", "--out", str(out), "--max-evaluations", "40", "--step-time", "10", *TINY], hook=hook)
    assert code == 130 and "interrupted" in capsys.readouterr().err
    document = json.loads(out.read_text())
    assert document["interrupted"] and list(document["objective"]["subsystems"]) == ["horizontal"]
    rep = document["objective"]["subsystems"]["horizontal"]
    assert rep["tuned"]["itae"] <= rep["table1"]["itae"] and max(rep["tuned"]["overshoot"].values()) <= 0.1
    table1 = tuning.table1()
    for name in tuning.GAIN_NAMES:
        assert [document["gains"][name][i] for i in (2, 3, 4)] == [table1[name][i] for i in (2, 3, 4)]
    tturt.simulate(SIM.eta0, SIM.eta_d, gains=str(out), t_end=1.0)


def test_optional_cma(tmp_path):
    try:
        import cma  # noqa: F401
    except ImportError:
        with pytest.raises(ValueError, match="needs the cma package"):
            run(["--optimizer", "cma", "--out", str(tmp_path / "g.json"), *TINY])
        return
    out = tmp_path / "g.json"
    assert run(["--optimizer", "cma", "--out", str(out), "--max-evaluations", "12", *TINY]) == 0
    assert json.loads(out.read_text())["evaluations"] <= 12


# --- bad input ------------------------------------------------------------------------

@pytest.mark.parametrize("argv, message", [
    (["--method", "fmincon"], "unknown method 'fmincon'"),
    (["--optimizer", "bfgs"], "unknown optimizer 'bfgs'"),
    (["--policy", "always"], "unknown policy 'always'"),
    (["--validation-policies", "never"], "unknown validation policy 'never'"),
    (["--starts", "0"], "starts must be a whole number >= 1"),
    (["--starts", "-3"], "starts must be a whole number >= 1"),
    (["--validation-starts", "0"], "validation_starts must be"),
    (["--validation-seed", "100"], "validation_seed must differ from seed"),
    (["--durations", "-1"], "durations must be a finite number >= 0"),
    (["--max-evaluations", "0"], "max_evaluations must be"),
    (["--tune", "kp", "gamma"], "unknown gain 'gamma'"),
    (["--log-range", "0"], "log_range must be"),
    (["--t-end", "nan"], "t_end must be"),
    (["--preset", "murky"], "preset: unknown preset 'murky'"),
    (["--method", "paper", "--water", "realistic"], "water and preset are for the closed-loop method"),
])
def test_bad_settings_are_refused_before_any_work(tmp_path, argv, message):
    def hook(*_):
        raise AssertionError("tuning started")

    with pytest.raises(ValueError, match=message):
        run(["--out", str(tmp_path / "g.json"), *argv], hook=hook)
    assert not (tmp_path / "g.json").exists()


def test_real_water_tuning_runs_random_cases_that_draw_their_conditions():
    settings = tuning.TuneSettings(water="realistic", setpoints="pitched", preset="real-water", starts=3,
                                   durations=(0.6, 1.5), validation_starts=2).check()
    train, held_out = tuning.training_specs(settings), tuning.validation_specs(settings, settings.policy)
    assert len(train) == 6 and len(held_out) == 4
    assert all(s.water == "realistic" and s.preset == "real-water" for s in train + held_out)
    assert all(abs(abs(s.eta_d[4]) - math.radians(20)) < 1e-12 for s in train)  # pitched set points
    assert {s.seed for s in train}.isdisjoint({s.seed for s in held_out})  # held out: other cases
    # The preset's policy stands unless another is named.
    assert settings.policy == "predictive" and all(s.switching_policy == "predictive" for s in train)
    assert tuning.training_specs(tuning.TuneSettings(water="realistic", preset="real-water", starts=1,
                                                     policy="dwell").check())[0].switching_policy == "dwell"


def test_the_banner_counts_the_runs_an_evaluation_has():
    # In real water there is no paper's start: the banner once said 7 starts for 6 cases.
    still = tuning.TuneSettings(starts=6, durations=(1.5, 2.0, 3.0)).check()
    real = tuning.TuneSettings(water="realistic", starts=6, durations=(1.5, 2.0, 3.0)).check()
    assert tuning._runs_per_evaluation(still, tuning.training_specs(still)).startswith(
        "21 runs per evaluation (7 starts x 3 durations")
    assert tuning._runs_per_evaluation(real, tuning.training_specs(real)).startswith(
        "18 runs per evaluation (6 real-water cases x 3 durations")


def test_empty_durations_are_refused():
    with pytest.raises(SystemExit) as info:  # argparse: --durations needs at least one
        parse(["--durations"])
    assert info.value.code == 2
    with pytest.raises(ValueError, match="at least one tilting duration"):
        tuning.TuneSettings(durations=()).check()


def test_an_unwritable_out_is_refused_before_tuning(tmp_path):
    def hook(*_):
        raise AssertionError("tuning started")

    with pytest.raises(ValueError, match="--out .*does not exist"):
        run(["--out", str(tmp_path / "no" / "such" / "g.json")], hook=hook)
    with pytest.raises(ValueError, match="--out .*is a folder"):
        run(["--out", str(tmp_path)], hook=hook)
    with pytest.raises(ValueError, match="--yaml .*does not exist"):
        run(["--out", str(tmp_path / "g.json"), "--yaml", str(tmp_path / "no" / "g.yaml")], hook=hook)
    with pytest.raises(ValueError, match="--yaml and --out name the same file"):
        run(["--out", str(tmp_path / "g.json"), "--yaml", str(tmp_path / "." / "g.json")], hook=hook)
    assert not list(tmp_path.iterdir())


def test_toml_is_refused_naming_yaml_before_any_work(tmp_path):
    def hook(*_):
        raise AssertionError("tuning started")

    with pytest.raises(ValueError, match=r"^--toml .*g\.toml: .*YAML.*use --yaml FILE"):
        run(["--out", str(tmp_path / "g.json"), "--toml", str(tmp_path / "g.toml")], hook=hook)
    assert not list(tmp_path.iterdir())
    assert "--toml" not in cli_tune.add_parser(argparse.ArgumentParser().add_subparsers()).format_help()
    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "tune", "--out", str(tmp_path / "g.json"), "--toml",
                           str(tmp_path / "g.toml")], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and len(proc.stderr.splitlines()) == 1, proc.stderr
    assert proc.stderr.startswith("tturt: error: --toml ") and "use --yaml FILE" in proc.stderr
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_a_scheduler_that_does_not_answer_is_refused(tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(ValueError, match="no Dask scheduler answered at tcp://127.0.0.1:9"):
        run(["--out", str(tmp_path / "g.json"), "--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "1"])


def test_without_scipy_the_error_says_how_to_get_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "scipy", None)
    monkeypatch.setitem(sys.modules, "scipy.optimize", None)
    with pytest.raises(ValueError, match=r"needs scipy .*: pip install scipy"):
        run(["--out", str(tmp_path / "g.json"), *TINY])


def test_the_command_line_reports_bad_input_as_exit_2(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "tune", "--method", "nope", "--out", str(tmp_path / "g.json")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "tturt: error: unknown method 'nope'" in proc.stderr


def test_tuning_steps_the_controllers_own_law_for_any_gains():
    """_core.law_force, the law the step responses use, is the controller's PD / PD-SMC
    (checked against eq. 14 with the sigmoid written out here) on the active DOFs, and
    takes gains that break eq. 18, which the paper's method explores."""
    from tturt import _core

    rng = np.random.default_rng(3)
    gains = _core.Gains()
    gains.kp, gains.kd, gains.p = rng.uniform(1, 100, 6), rng.uniform(0.01, 0.1, 6), rng.uniform(1, 10, 6)
    gains.lambda_, gains.a = rng.uniform(0.1, 2, 6), rng.uniform(1, 20, 6)
    active = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 1.0])
    e, e_dot = rng.normal(size=6), rng.normal(size=6)
    s = e_dot + gains.lambda_ * e
    pd = gains.kp * e + gains.kd * e_dot
    smc = pd + gains.p * (2.0 / (1.0 + np.exp(-gains.a * s)) - 1.0)
    sigmoid = _core.SwitchingFunction.SIGMOID
    np.testing.assert_allclose(_core.law_force(_core.ControlLaw.PDSMC, sigmoid, gains, active, e, e_dot),
                               smc * active, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(_core.law_force(_core.ControlLaw.PD, sigmoid, gains, active, e, e_dot),
                               pd * active, rtol=1e-14, atol=1e-14)
