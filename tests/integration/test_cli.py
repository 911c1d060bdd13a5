"""The `tturt` command line, run as a user would (a subprocess of the installed command)."""
import csv
import json

import numpy as np
import pytest

import tturt
from cli_helpers import tturt_cli

REQUIRED = {"controller", "tilt_duration", "converged", "final_max_dimless", "mean_error_norm", "switches"}


@pytest.mark.slow
def test_sweep_writes_results_and_figures(tmp_path):
    out = tmp_path / "results"
    proc = tturt_cli("sweep", "--durations", "0.3", "0.9", "--t-end", "20", "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert "PD-SMC" in proc.stdout and "paper" in proc.stdout
    document = json.loads((out / "results.json").read_text())
    assert document["schema_version"] == 1 and document["tturt_version"] == tturt.__version__
    records = document["results"]
    # Every record carries its full spec, which reruns it exactly.
    first = tturt.RunSpec.from_dict(records[0]["spec"])
    assert first.run().mean_error_norm == pytest.approx(records[0]["mean_error_norm"], rel=0, abs=0)
    assert "wall_time_s" not in records[0] and json.loads((out / "timing.json").read_text())["runs"]
    # The default variants: the paper's PD and PD-SMC beside the beyond-the-paper policies.
    assert len(records) == 8
    assert {(r["controller"], r["switching_policy"], r["gains"]) for r in records} == {
        ("pd", "paper", "table1"), ("pdsmc", "paper", "table1"),
        ("pdsmc", "predictive", "tuned"), ("pdsmc", "rate-gate", "tuned")}
    assert {r["tilt_duration"] for r in records} == {0.3, 0.9}
    for record in records:
        assert REQUIRED <= set(record)
        assert isinstance(record["converged"], bool) and record["switches"] >= 1
        assert (record["paper_claim"] == "beyond the paper") == (record["switching_policy"] != "paper")
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 8 and REQUIRED <= set(rows[0])
    assert b"\r" not in (out / "results.csv").read_bytes()  # tturt's one line ending
    runs = np.load(out / "runs.npz")
    assert runs["pdsmc_300ms/eta"].shape == (2000, 6)
    assert runs["pdsmc-predictive-tuned_900ms/eta"].shape == (2000, 6)
    for name in ("fig5_phase_pd.png", "fig5_phase_pdsmc.png", "fig5_phase_pdsmc-predictive-tuned.png",
                 "fig5_phase_pdsmc-rate-gate-tuned.png", "fig9_error_norm.png",
                 "timeseries_300ms.png", "timeseries_900ms.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name


@pytest.mark.slow
def test_sweep_keeps_every_run_of_durations_a_fraction_of_a_millisecond_apart(tmp_path):
    """0.3 and 0.3004 s used to share the key pd_300ms: one trajectory and one figure were lost."""
    out = tmp_path / "results"
    proc = tturt_cli("sweep", "--durations", "0.3", "0.3004", "--variants", "pd", "--t-end", "5", "--out", str(out),
                     "--quiet")
    assert proc.returncode == 0, proc.stderr
    runs = np.load(out / "runs.npz")
    assert {key.split("/")[0] for key in runs.files} == {"pd_300ms", "pd_300.4ms"}
    assert not np.array_equal(runs["pd_300ms/configuration"], runs["pd_300.4ms/configuration"]) or \
        not np.array_equal(runs["pd_300ms/eta"], runs["pd_300.4ms/eta"])
    assert (out / "timeseries_300ms.png").exists() and (out / "timeseries_300.4ms.png").exists()


@pytest.mark.slow
def test_sweep_reads_a_gains_file_for_every_variant(tmp_path):
    import tturt

    gains = tmp_path / "mine.json"
    table = tturt.Gains.table1()
    gains.write_text(json.dumps({"gains": {"kp": (table.kp * 2).tolist()}}))
    out = tmp_path / "r"
    proc = tturt_cli("sweep", "--durations", "0.6", "--variants", "pdsmc/rate-gate", "--gains", str(gains),
                     "--t-end", "10", "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    [record] = json.loads((out / "results.json").read_text())["results"]
    direct = tturt.simulate(tturt.SCENARIOS["simulation"].eta0, tturt.SCENARIOS["simulation"].eta_d,
                            tilt_duration=0.6, t_end=10.0, switching_policy="rate-gate", gains=str(gains))
    assert record["mean_error_norm"] == direct.mean_error_norm
    assert (out / "fig5_phase_pdsmc-rate-gate-mine.png").exists()


@pytest.mark.slow
def test_sweep_runs_a_preset_as_its_own_variant():
    proc = tturt_cli("sweep", "--preset", "real-water", "--durations", "0.6", "--t-end", "5", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert "predictive  preset" in proc.stdout and "beyond the paper" in proc.stdout
    bad = tturt_cli("sweep", "--variants", "pdsmc/paper/preset", "--durations", "0.6", "--t-end", "1", "--quiet")
    assert bad.returncode == 2 and "gains 'preset' takes the preset's" in bad.stderr


@pytest.mark.slow
def test_sweep_records_agree_with_the_library(tmp_path):
    import tturt

    out = tmp_path / "r"
    proc = tturt_cli("sweep", "--scenario", "experiment", "--durations", "0.6", "--controllers", "pdsmc",
                     "--t-end", "10", "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    [record] = json.loads((out / "results.json").read_text())["results"]
    spec = tturt.SCENARIOS["experiment"]
    direct = tturt.simulate(spec.eta0, spec.eta_d, controller="pdsmc", tilt_duration=0.6, t_end=10.0, **spec.options)
    assert record["mean_error_norm"] == pytest.approx(direct.mean_error_norm, rel=1e-12)
    assert record["switches"] == direct.switches


@pytest.mark.slow
def test_simulate_command_plots_one_run(tmp_path):
    plot, report = tmp_path / "run.png", tmp_path / "run.json"
    proc = tturt_cli("simulate", "--controller", "pd", "--tilt-duration", "0.3", "--t-end", "5",
                     "--plot", str(plot), "--json", str(report))
    data = json.loads(report.read_text())
    assert proc.returncode == (0 if data["converged"] else 3), proc.stderr  # 5 s: not yet converged
    assert plot.read_bytes()[:4] == b"\x89PNG"
    assert data["controller"] == "pd" and data["tilt_duration"] == 0.3 and "converged" in data


@pytest.mark.parametrize("args, message", [
    (("sweep", "--durations", "-0.3"), "tilt_duration"),
    (("sweep", "--t-end", "0"), "--t-end"),
    (("sweep", "--workers", "0"), "workers"),
    (("simulate", "--step", "0.003", "--plot", ""), "step"),
    (("simulate", "--controller", "pid"), "controller"),
    (("simulate", "--seed", "-1", "--plot", ""), "seed"),
    (("sil", "--plot", "x.png"), "--log"),
    (("sweep", "--variants", "pdsmc/bang-bang"), "switching_policy"),
    (("sweep", "--out", "/etc/passwd"), "exists and is not a folder"),
    (("sweep", "--gains", "/nonexistent/g.json"), "unknown gains"),
    (("sweep", "--out", "/proc/tturt/x"), "cannot create it"),
    (("sweep", "--variants", "pdsmc/paper/secret"), "gains"),
    (("sweep", "--variants", "pdsmc/paper/tuned/x"), "LAW[/POLICY[/GAINS]]"),
    (("simulate", "--switching-policy", "rate-gate", "--policy-option", "horizon=3", "--plot", ""),
     "policy_options.horizon: is not an option of policy 'rate-gate'"),
    (("simulate", "--switching-policy", "rate-gate", "--policy-option", "gate", "--plot", ""), "KEY=NUMBER"),
    (("simulate", "--controller-failed", "0", "1", "2", "--plot", ""), "failed_thrusters"),
    (("simulate", "--gains", "/nonexistent/g.json", "--plot", ""), "gains: /nonexistent/g.json: cannot read"),
    # an OverflowError (exit 1) before; then "negative dimensions", and --t-end blamed for --control-period
    (("simulate", "--t-end", "1e308", "--plot", ""), "--t-end: must be at most 2^53 periods of 0.01 s"),
    (("simulate", "--control-period", "10", "--plot", ""), "--control-period: must be at most 1 s"),
    (("simulate", "--control-period", "0.3", "--t-end", "1", "--plot", ""),
     "--t-end: must be a whole multiple of 0.3 s, got 1"),
])
def test_bad_cli_input_exits_2_with_a_message(args, message):
    proc = tturt_cli(*args)
    assert proc.returncode == 2
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
def test_simulate_out_writes_the_trajectory_the_metrics_and_the_scenario(tmp_path):
    out = tmp_path / "run"
    proc = tturt_cli("simulate", "--t-end", "8", "--tilt-duration", "0.9", "--eta-noise", "0.002", "0.2",
                     "--seed", "3", "--thrust-lag", "0.05", "--max-thrust", "50", "--current", "0.05", "0", "0",
                     "--failed-thrusters", "2", "--gains", "tuned", "--out", str(out), "--quiet")
    assert proc.returncode in (0, 3), proc.stderr
    written = ["metrics.json", "run.png", "scenario.yaml", "trajectory.csv", "trajectory.npz"]
    assert sorted(p.name for p in out.iterdir()) == [".tturt-manifest.json", *written]
    assert json.loads((out / ".tturt-manifest.json").read_text()) == {"tool": "tturt simulate", "written": written}
    document = json.loads((out / "metrics.json").read_text())
    spec = tturt.RunSpec.load(out / "metrics.json")  # the document reruns the run
    result = spec.run()
    assert result.metrics() == {k: (float(v) if v == "inf" else v) for k, v in document.items() if k in result.metrics()}
    assert tturt.RunSpec.load(out / "scenario.yaml").run().metrics() == result.metrics()
    trajectory = np.load(out / "trajectory.npz")
    assert sorted(trajectory) == sorted(("t", "eta", "nu", "alpha", "thrust", "configuration", "tilting", "dimless"))
    for name in trajectory:
        np.testing.assert_array_equal(trajectory[name], getattr(result, name))
    with open(out / "trajectory.csv") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = np.array([[float(x) for x in row] for row in reader])
    assert header[:8] == ["t", "eta_0", "eta_1", "eta_2", "eta_3", "eta_4", "eta_5", "nu_0"]
    assert len(header) == 1 + 6 + 6 + 1 + 4 + 1 + 1 + 6 and len(rows) == 800
    np.testing.assert_array_equal(rows[:, 1:7], result.eta)  # shortest exact form: bit for bit
    np.testing.assert_array_equal(rows[:, header.index("tilting")], result.tilting)
    # Everything that makes the run is in the document: the scenario with every parameter.
    scenario = document["scenario"]
    assert scenario["simulation"]["noise"]["seed"] == 3 and scenario["simulation"]["noise"]["eta_std"][0] == 0.002
    assert scenario["plant"]["thrusters"]["time_constant"] == 0.05
    assert scenario["plant"]["thrusters"]["failed"] == [2]
    assert scenario["plant"]["disturbance"]["current_ned"] == [0.05, 0.0, 0.0]
    assert scenario["controller"]["max_thrust"] == 50.0 and scenario["controller"]["tilt_duration"] == 0.9
    assert scenario["controller"]["gains"]["kp"] == list(tturt.model.library.make_gains("tuned").kp)
    assert document["kind"] == "tturt simulate" and document["tturt_version"] == tturt.__version__


@pytest.mark.slow
def test_simulate_json_reruns_through_the_command_line(tmp_path):
    first, again = tmp_path / "a.json", tmp_path / "b.json"
    proc = tturt_cli("simulate", "--t-end", "5", "--controller", "pd", "--seed", "2", "--nu-noise", "0.001", "0.1",
                     "--plot", "", "--json", first)
    assert proc.returncode in (0, 3), proc.stderr
    proc = tturt_cli("simulate", "--scenario", first, "--plot", "", "--json", again)
    assert proc.returncode in (0, 3), proc.stderr
    a, b = json.loads(first.read_text()), json.loads(again.read_text())
    assert a["mean_error_norm"] == b["mean_error_norm"] and a["scenario"] == b["scenario"]


def test_simulate_out_with_metrics_only(tmp_path):
    proc = tturt_cli("simulate", "--t-end", "2", "--record-every", "0", "--out", tmp_path / "m", "--quiet")
    assert proc.returncode in (0, 3), proc.stderr
    assert sorted(p.name for p in (tmp_path / "m").iterdir()) == [".tturt-manifest.json", "metrics.json",
                                                                  "scenario.yaml"]
    assert "no trajectory" in proc.stderr


@pytest.mark.parametrize("args, message", [
    (("simulate", "--out", "/etc/passwd"), "exists and is not a folder"),
    (("replay", "/nonexistent/run.lcm"), "no such file"),
    (("replay", "/etc"), "is a folder"),
    (("replay", "/etc/passwd"), "not an LCM log"),
    (("log", "export", "/nonexistent/run.lcm", "--csv", "/tmp"), "no such file"),
    (("log", "export", "/etc/passwd", "--csv", "/tmp/tturt-export-test"), "not an LCM log"),
    (("log", "metrics", "/etc/hostname"), "not an LCM log"),
])
def test_bad_log_and_output_input_exits_2_with_one_line(args, message):
    proc = tturt_cli(*args)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


# --- what every --scenario FILE takes (fresh-clone review) ---------------------------------

#: The keys of a simulate report that are its metrics, not the run's fields.
METRICS = {"converged", "final_max_dimless", "mean_error_norm", "switches", "diverged", "diverged_at"}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    path = tmp_path_factory.mktemp("report") / "rep.json"
    proc = tturt_cli("simulate", "--t-end", "3", "--plot", "", "--json", path)
    assert proc.returncode in (0, 3), proc.stderr
    return path


def test_a_simulate_report_holds_no_null_the_scenario_reader_would_read(report):
    document = json.loads(report.read_text())
    assert [k for k, v in document.items() if v is None and k not in METRICS] == []


@pytest.mark.parametrize("with_nulls", [False, True], ids=["report", "report-of-tturt-0.2-with-nulls"])
@pytest.mark.slow
def test_every_tool_takes_a_simulate_report_as_its_scenario(report, tmp_path, with_nulls):
    path = report
    if with_nulls:  # as simulate wrote it before: the unset fields as null
        document = json.loads(report.read_text())
        document.update(gains=None, model_error=None, policy_options=None, cg_offset=None, current=None)
        path = tmp_path / "old.json"
        path.write_text(json.dumps(document))
    scenario = json.loads(report.read_text())["scenario"]
    runs = [("simulate", "--scenario", path, "--plot", ""),
            ("sweep", "--scenario", path, "--durations", "0.6", "--controllers", "pdsmc", "--quiet"),
            ("map", "--scenario", path, "--starts", "1", "--durations", "0.6", "--controllers", "pdsmc",
             "--switching-policies", "paper", "--workers", "1", "--out", tmp_path / "map", "--quiet")]
    for args in runs:
        proc = tturt_cli(*args)
        assert proc.returncode in (0, 3), (args[0], proc.stderr)
        assert "no value" not in proc.stderr and "Traceback" not in proc.stderr, (args[0], proc.stderr)
    assert json.loads((tmp_path / "map" / "map.json").read_text())["settings"]["t_end"] == 3
    # The library's readers are the same one: RunSpec.load, simulate(scenario=...), tturt sil's.
    assert tturt.RunSpec.load(path).scenario_of().to_dict() == tturt.RunSpec(scenario=str(path)).scenario_of().to_dict()
    assert tturt.simulate(scenario=str(path)).spec.scenario_of().simulation.t_end == scenario["simulation"]["t_end"]
    from tturt.vehicle.sil import SilOptions

    sim_yaml, _, _ = SilOptions(duration=1.0, scenario=str(path)).scenario_files()
    assert "t_end" in sim_yaml


@pytest.mark.parametrize("text", ["", "# nothing but a comment\n\n", "{}\n", "---\n"])
@pytest.mark.slow
def test_an_empty_scenario_is_run_with_one_warning(tmp_path, text):
    name = "empty.json" if text.startswith("{") else "empty.yaml"
    path = tmp_path / name
    path.write_text(text)
    proc = tturt_cli("simulate", "--scenario", path, "--t-end", "1", "--plot", "")
    assert proc.returncode in (0, 3), proc.stderr
    warnings = [line for line in proc.stderr.splitlines() if "warning" in line]
    assert warnings == [f"tturt: warning: {path}: an empty scenario: the defaults"], proc.stderr
    # sweep reads it once per run: still one line
    proc = tturt_cli("sweep", "--scenario", path, "--t-end", "1", "--durations", "0.3", "0.6", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.splitlines() == [f"tturt: warning: {path}: an empty scenario: the defaults"]


def test_a_scenario_with_content_gives_no_warning(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("# a comment\nsimulation:\n  t_end: 1\n")
    proc = tturt_cli("simulate", "--scenario", path, "--plot", "")
    assert proc.returncode in (0, 3) and "warning" not in proc.stderr, proc.stderr


def test_the_comparison_names_the_durations_where_a_controller_diverged():
    from tturt.cli import format_comparison

    def record(controller, duration, norm, diverged=False):
        return {"controller": controller, "tilt_duration": duration, "mean_error_norm": norm, "diverged": diverged,
                "switching_policy": "paper", "gains": "table1"}

    records = [record("pd", 0.3, 1.0), record("pdsmc", 0.3, 0.5),
               record("pd", 2.5, float("inf"), True), record("pdsmc", 2.5, 0.4),
               record("pd", 3.0, 2.0), record("pdsmc", 3.0, float("inf"), True),
               record("pd", 3.5, float("nan"), True), record("pdsmc", 3.5, float("inf"), True)]
    lines = format_comparison(records).splitlines()
    assert [line.split()[0] for line in lines] == ["300", "2500", "3000", "3500"]
    assert "-50% vs PD" in lines[0]
    assert lines[1].endswith("2500 ms: n/a (PD diverged)")
    assert lines[2].endswith("3000 ms: n/a (PD-SMC diverged)")
    assert lines[3].endswith("3500 ms: n/a (PD and PD-SMC diverged)")
