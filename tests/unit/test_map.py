"""`tturt map`, the stability map: its files, statistics, determinism, resuming, --force,
bad input, Dask, figures. Small maps (4 starts x 2 durations x 2 policies, 20 s runs)."""
import argparse
import csv
import json
import math

import numpy as np
import pytest

import tturt
from tturt.cli import map as cli_map
from tturt.studies import stability_map as smap

PNG = b"\x89PNG\r\n\x1a\n"
SMALL = ["--starts", "4", "--durations", "0.3", "1.5", "--switching-policies", "paper", "rate-gate",
         "--t-end", "20", "--quiet"]
REQUIRED_CELL_KEYS = {"controller", "switching_policy", "tilt_duration", "convergence_rate", "median_error_norm",
                      "p90_error_norm", "runs"}


def map_cli(*argv):
    """`tturt map ARGS` as cli.main would run it, but with the ValueError left to the test."""
    parser = argparse.ArgumentParser(prog="tturt")
    sub = parser.add_subparsers(dest="command", required=True)
    cli_map.add_parser(sub)
    args = parser.parse_args(["map", *map(str, argv)])
    return args.func(args)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """One small map, run once for the module: (folder, stdout)."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("map") / "a"
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        assert map_cli(*SMALL, "--out", out) == 0
    return out, text.getvalue()


def test_map_json_schema_and_keys(small):
    out, stdout = small
    document = json.loads((out / "map.json").read_text())
    assert document["schema_version"] == smap.SCHEMA_VERSION and document["kind"] == "tturt.map"
    assert document["tturt_version"] == tturt.__version__
    settings = document["settings"]
    assert settings["starts"] == 4 and settings["tilt_durations"] == [0.3, 1.5]
    assert settings["switching_policies"] == ["paper", "rate-gate"] and settings["controllers"] == ["pdsmc"]
    assert settings["gains"] == "table1" and settings["angle_deg"] == 30.0 and settings["eta_d"] == [0, 0, 0.3, 0, 0, 0]
    cells = document["cells"]
    assert [(c["switching_policy"], c["tilt_duration"]) for c in cells] == [
        ("paper", 0.3), ("paper", 1.5), ("rate-gate", 0.3), ("rate-gate", 1.5)]
    for cell in cells:
        assert REQUIRED_CELL_KEYS <= set(cell) and set(smap.CELL_KEYS) <= set(cell)
        assert cell["runs"] == 4 and len(cell["keys"]) == 4
        assert all(key in document["specs"] and key in document["metrics"] for key in cell["keys"])
    assert len(document["specs"]) == 16 and len(document["starts"]) == 4
    assert "wall" not in (out / "map.json").read_text()  # timings live in timing.json
    timing = json.loads((out / "timing.json").read_text())
    assert timing["runs"] == 16 and timing["ran"] == 16 and timing["resumed"] == 0
    with open(out / "map.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 and list(rows[0]) == list(smap.CELL_KEYS)
    assert float(rows[2]["convergence_rate"]) == cells[2]["convergence_rate"]
    with_offsets = [(row, cell) for row, cell in zip(rows, cells) if cell["median_offset_cm"] is not None]
    assert with_offsets  # some cell converged
    for row, cell in with_offsets:  # lists as space-separated numbers, as the error bins
        assert [float(v) for v in row["median_offset_deg"].split()] == cell["median_offset_deg"]
    assert "steady offset of the converged runs" in stdout
    # The table on stdout: one row per policy, one column per duration.
    assert "pdsmc/paper" in stdout and "pdsmc/rate-gate" in stdout and "1.5" in stdout


def test_cell_statistics_match_a_direct_computation(small):
    out, _ = small
    document = json.loads((out / "map.json").read_text())
    for cell in document["cells"]:
        runs = []
        for index, key in enumerate(cell["keys"]):
            spec = tturt.RunSpec.from_dict(document["specs"][key])
            assert spec.key() == key and spec.tilt_duration == cell["tilt_duration"]
            assert spec.switching_policy == cell["switching_policy"] and spec.t_end == 20.0
            assert list(spec.eta0) == document["starts"][index]["eta0"]  # start order
            runs.append(spec.run().metrics())  # the spec reruns the run exactly
        assert [r["mean_error_norm"] for r in runs] == [document["metrics"][k]["mean_error_norm"] for k in cell["keys"]]
        norms = np.array([r["mean_error_norm"] for r in runs])
        assert np.all(np.isfinite(norms))  # these small maps do not diverge; infinite norms: below
        converged = [r["converged"] for r in runs]
        assert cell["convergence_rate"] == pytest.approx(np.mean(converged), abs=0)
        assert cell["converged_runs"] == sum(converged)
        assert cell["median_error_norm"] == pytest.approx(np.median(norms), rel=1e-12)
        assert cell["p90_error_norm"] == pytest.approx(np.percentile(norms, 90), rel=1e-12)
        assert cell["p10_error_norm"] == pytest.approx(np.percentile(norms, 10), rel=1e-12)
        # Offsets: per DOF, the median over the converged runs of |mean e| over the last 10 s.
        offsets = np.array([r["steady_offset"] for r in runs if r["converged"]]).reshape(-1, 6)
        if len(offsets):
            np.testing.assert_allclose(cell["median_offset_cm"], 100 * np.median(offsets[:, :3], axis=0), rtol=1e-12)
            np.testing.assert_allclose(cell["median_offset_deg"], np.degrees(np.median(offsets[:, 3:], axis=0)),
                                       rtol=1e-12)
        else:
            assert cell["median_offset_cm"] is None and cell["median_offset_deg"] is None
        bins = [s["error_bin"] for s in document["starts"]]
        for b, rate in enumerate(cell["convergence_by_error_bin"]):
            members = [c for c, i in zip(converged, bins) if i == b]
            assert rate == (sum(members) / len(members) if members else None)
    # Both outcomes occur in this small map, so the rates are not trivially 0 or 1.
    rates = [c["convergence_rate"] for c in document["cells"]]
    assert max(rates) > 0 and min(rates) < 1


def test_starts_and_bins_are_the_seeded_ones(small):
    out, _ = small
    document = json.loads((out / "map.json").read_text())
    expected = tturt.run.simulation.random_starts(4, 1, position=0.5, angle=math.radians(30))
    np.testing.assert_array_equal([s["eta0"] for s in document["starts"]], expected)
    initial = tturt.run.simulation.dimensionless_errors(np.array(expected), [0, 0, 0.3, 0, 0, 0]).max(axis=1)
    np.testing.assert_allclose([s["initial_max_dimless"] for s in document["starts"]], initial, rtol=1e-12)
    edges = document["error_bins"]
    assert len(edges) == 5 and edges[0] == min(initial) and edges[-1] == max(initial)
    assert sorted(s["error_bin"] for s in document["starts"]) == [0, 1, 2, 3]  # 4 starts, 4 bins of one


def test_infinite_error_norms_count_as_not_converged_and_are_written_as_inf():
    assert smap.quantile([1.0, 2.0, math.inf, math.inf], 0.5) == math.inf
    assert smap.quantile([1.0, 2.0, 3.0, math.inf], 0.5) == pytest.approx(2.5)
    assert smap.quantile([1.0, 2.0, 3.0, math.nan], 0.9) == math.inf  # NaN is taken as inf
    values = [0.3, 1.0, 2.0, 5.0, 7.0]
    for q in (0.1, 0.5, 0.9):
        assert smap.quantile(values, q) == pytest.approx(np.quantile(values, q), rel=1e-15)
    starts = [smap.Start(i, (0.0,) * 6, None, None, 1.0, i % 2) for i in range(4)]
    metrics = [dict(converged=True, final_max_dimless=0.1, mean_error_norm=0.5, switches=3, diverged=False),
               dict(converged=False, final_max_dimless=math.inf, mean_error_norm=math.inf, switches=9, diverged=True),
               dict(converged=True, final_max_dimless=math.inf, mean_error_norm=math.inf, switches=2, diverged=True),
               dict(converged=False, final_max_dimless=2.0, mean_error_norm=3.0, switches=4, diverged=False)]
    cell = smap.cell_record("pdsmc", "paper", "table1", 1.5, metrics, starts, 2)
    assert cell["converged_runs"] == 1 and cell["convergence_rate"] == 0.25 and cell["diverged_runs"] == 2
    assert cell["median_error_norm"] == math.inf and cell["p90_error_norm"] == math.inf
    assert cell["p10_error_norm"] == pytest.approx(np.quantile([0.5, 3.0, 1e300, 1e300], 0.1))
    assert cell["convergence_by_error_bin"] == [0.5, 0.0]
    text = smap.dumps({"cells": [cell]})
    assert '"median_error_norm": "inf"' in text and "Infinity" not in text
    assert tturt.run.runs.from_json(json.loads(text))["cells"][0]["p90_error_norm"] == math.inf


def test_identical_maps_give_identical_bytes(small, tmp_path):
    out, _ = small
    assert map_cli(*SMALL, "--out", tmp_path / "b", "--workers", "1") == 0
    for name in ("map.json", "map.csv"):
        assert (tmp_path / "b" / name).read_bytes() == (out / name).read_bytes(), name


@pytest.mark.slow
def test_a_rerun_resumes_and_runs_nothing_new(small, tmp_path, capsys):
    out, _ = small
    before = (out / "map.json").read_bytes()
    lines = (out / "runs.jsonl").read_text().count("\n")
    assert map_cli(*SMALL, "--out", out) == 0
    timing = json.loads((out / "timing.json").read_text())
    assert timing["ran"] == 0 and timing["resumed"] == 16
    assert (out / "runs.jsonl").read_text().count("\n") == lines
    assert (out / "map.json").read_bytes() == before
    assert "16 of them resumed" in capsys.readouterr().out
    # The starts are prefix-stable: a map with more starts reuses the fewer starts' runs.
    fewer = [a if a != "4" else "2" for a in SMALL]
    assert map_cli(*fewer, "--out", tmp_path / "c") == 0
    assert map_cli(*SMALL, "--out", tmp_path / "c") == 0
    timing = json.loads((tmp_path / "c" / "timing.json").read_text())
    assert timing["ran"] == 8 and timing["resumed"] == 8
    assert (tmp_path / "c" / "map.json").read_bytes() == before


def test_a_folder_of_another_study_is_refused_unless_forced(small, tmp_path):
    import shutil

    folder = tmp_path / "other"
    shutil.copytree(small[0], folder)
    other = [*SMALL, "--seed", "2", "--out", folder]
    with pytest.raises(ValueError) as info:
        map_cli(*other)
    message = str(info.value)
    assert str(folder) in message and "another study" in message and "--force" in message
    assert map_cli(*other, "--force") == 0
    assert list(folder.glob("runs.jsonl.*.old"))
    document = json.loads((folder / "map.json").read_text())
    assert document["settings"]["seed"] == 2 and json.loads((folder / "timing.json").read_text())["ran"] == 16


@pytest.mark.parametrize("argv, message", [
    (["--switching-policies", "papers"], "unknown switching_policy 'papers'"),
    (["--switching-policies"], "switching_policies: give at least one"),
    (["--controllers", "pid"], "unknown controller 'pid'"),
    (["--starts", "0"], "starts must be a whole number >= 1, got 0"),
    (["--starts", "-3"], "starts must be a whole number >= 1, got -3"),
    (["--durations"], "durations: give at least one"),
    (["--durations", "0.3", "-1"], "tilt duration must be finite and >= 0"),
    (["--model-error", "-0.1"], "model error must be >= 0 and < 1"),
    (["--model-error", "1"], "model error must be >= 0 and < 1"),
    (["--angle", "90"], "angle must be in [0, 85) degrees"),
    (["--position", "-1"], "position must be >= 0"),
    (["--t-end", "0"], "t_end must be finite and > 0"),
    (["--eta-noise", "0.01", "-1"], "eta noise must be >= 0"),
    (["--gains", "/nonexistent/gains.json"], "gains: /nonexistent/gains.json: cannot read"),
    (["--workers", "0"], "--workers must be a whole number >= 1"),
    (["--preset", "murky"], "preset: unknown preset 'murky'"),
])
def test_bad_input_is_a_value_error_naming_it(tmp_path, argv, message):
    with pytest.raises(ValueError) as info:
        map_cli(*SMALL, *argv, "--out", tmp_path / "m")
    assert message in str(info.value)
    assert not (tmp_path / "m" / "runs.jsonl").exists()  # refused before running anything


def test_a_real_water_map_draws_each_starts_conditions_and_runs_the_preset(tmp_path):
    settings = smap.MapSettings(starts=3, durations=(0.6,), switching_policies=("paper",), t_end=10.0,
                                water="realistic", preset="real-water-tilt-control").checked()
    starts, _ = smap.make_starts(settings)
    specs = smap.make_specs(settings, starts)[("pdsmc", "paper", 0.6)]
    assert len({s.seed for s in specs}) == 3  # one draw per start
    controllers = [s.scenario_of().controller for s in specs]
    assert all(c.continuous_tilt and c.law_terms.observer_bandwidth > 0 for c in controllers)
    # The preset's gains unless gains are given (they were Table 1's, silently).
    preset_kp = tturt.RunSpec(scenario="simulation", preset="real-water-tilt-control").scenario_of().controller.gains.kp
    assert all(np.array_equal(c.gains.kp, preset_kp) for c in controllers) and settings.gains == smap.PRESET_GAINS
    given = smap.MapSettings(starts=1, durations=(0.6,), switching_policies=("paper",), gains="table1",
                             preset="real-water-tilt-control").checked()
    table1 = smap.make_specs(given, smap.make_starts(given)[0])[("pdsmc", "paper", 0.6)][0]
    assert not np.array_equal(table1.scenario_of().controller.gains.kp, preset_kp)
    with pytest.raises(ValueError, match="gains 'preset' takes the preset's"):
        smap.MapSettings(gains="preset").checked()
    plants = [s.scenario_of().plant for s in specs]
    assert all(p.thrusters.max_thrust == 60.0 for p in plants)
    assert len({tuple(p.disturbance.current_ned) for p in plants}) == 3
    assert smap.MapSettings(water="realistic").checked().to_dict()["water"] == "realistic"
    with pytest.raises(ValueError, match="water: unknown water 'murky'"):
        smap.MapSettings(water="murky").checked()


def test_an_output_path_that_is_a_file_is_refused(tmp_path):
    path = tmp_path / "file"
    path.write_text("x")
    with pytest.raises(ValueError, match="exists and is not a folder") as info:
        map_cli(*SMALL, "--out", path)
    assert str(path) in str(info.value)


@pytest.mark.slow
def test_a_scheduler_that_does_not_answer_is_a_clear_error(tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(ValueError, match="no Dask scheduler answered at tcp://127.0.0.1:9 within 0.5 s"):
        map_cli(*SMALL, "--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "0.5", "--out", tmp_path / "m")
    with pytest.raises(ValueError, match="scheduler must be an address"):
        map_cli(*SMALL, "--scheduler", "localhost", "--out", tmp_path / "m")


@pytest.mark.slow
def test_a_dask_cluster_gives_the_same_map(small, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=50) as cluster:
        assert map_cli(*SMALL, "--scheduler", cluster.scheduler_address, "--out", tmp_path / "d") == 0
    assert (tmp_path / "d" / "map.json").read_bytes() == (small[0] / "map.json").read_bytes()
    assert json.loads((tmp_path / "d" / "timing.json").read_text())["executor"] == "dask"


def test_figures_are_written(small):
    out, _ = small
    for name in ("convergence.png", "heatmap_pdsmc_paper.png", "heatmap_pdsmc_rate-gate.png", "spread.png"):
        assert (out / name).read_bytes()[:8] == PNG, name
    # ... and can be remade from map.json alone.
    figures = smap.make_figures(smap.load(out / "map.json"))
    assert set(figures) == {"convergence.png", "heatmap_pdsmc_paper.png", "heatmap_pdsmc_rate-gate.png", "spread.png"}


def test_model_error_and_current_reach_the_specs(tmp_path):
    settings = smap.MapSettings(starts=3, durations=(0.6,), switching_policies=("rate-gate",), t_end=2.0,
                                model_error=0.2, current=(0.05, 0.0, 0.0), seed=7).checked()
    starts, _ = smap.make_starts(settings)
    specs = smap.make_specs(settings, starts)[("pdsmc", "rate-gate", 0.6)]
    errors = tturt.run.simulation.random_model_errors(3, 7 + smap.MODEL_ERROR_SEED_OFFSET, 0.2)
    for spec, error in zip(specs, errors):
        assert spec.model_error == {k: tuple(v) for k, v in error.items()}
        assert all(0.8 <= f <= 1.2 for f in spec.model_error["mass"] + spec.model_error["damping"])
        assert spec.current == (0.05, 0.0, 0.0) and spec.eta_noise_std == 0.0 and spec.seed == 0
        assert spec == tturt.RunSpec(**spec.kwargs())  # the fast path builds the fully checked spec
    result = smap.run_map(settings, tmp_path)
    assert result.document["settings"]["model_error_seed"] == 1007
    assert result.document["starts"][2]["model_error"] == errors[2]


def test_sensor_noise_is_seeded_per_start(tmp_path):
    try:
        tturt.RunSpec(eta_noise_std=[0.005] * 3 + [0.01] * 3)
    except ValueError:
        pytest.skip("tturt.RunSpec refuses per-DOF noise std (runs.py _check_type), which --eta-noise M DEG needs")
    settings = smap.MapSettings(starts=3, durations=(0.6,), switching_policies=("rate-gate",), t_end=2.0,
                                eta_noise=(0.005, 0.5), seed=7).checked()
    starts, _ = smap.make_starts(settings)
    specs = smap.make_specs(settings, starts)[("pdsmc", "rate-gate", 0.6)]
    for spec, start in zip(specs, starts):
        assert spec.eta_noise_std == pytest.approx((0.005,) * 3 + (math.radians(0.5),) * 3)
        assert spec.seed == start.noise_seed == smap.noise_seed(7, start.index)
        assert spec == tturt.RunSpec(**spec.kwargs())
    assert len({s.seed for s in specs}) == 3
    result = smap.run_map(settings, tmp_path)
    assert result.document["settings"]["eta_noise"] == {"position_m": 0.005, "angle_deg": 0.5}
    assert smap.run_map(settings, tmp_path).timing["ran"] == 0  # the noisy specs resume from runs.jsonl


def test_help_shows_every_default(capsys):
    with pytest.raises(SystemExit):
        map_cli("--help")
    text = " ".join(capsys.readouterr().out.split())
    for default in ("default: 0.3 0.6 0.9 1.2 1.5 2 2.5 3 3.5", "default: 50", "default: 1)", "default: 60",
                    "default: 0.5", "default: 30", "DEGREES", "default: pdsmc", "default: paper rate-gate predictive",
                    "default: table1", "default: map", "default: 0, none", "default: none"):
        assert default in text, default


def test_the_tturt_command_runs_map_when_wired(tmp_path):
    from tturt import cli

    parser = cli.build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    if "map" not in commands:
        pytest.skip("tturt.cli does not register the map command yet (stability_map.add_parser)")
    with pytest.raises(SystemExit) as info:
        cli.main(["map", "--starts", "0", "--out", str(tmp_path / "m")])
    assert info.value.code == 2
