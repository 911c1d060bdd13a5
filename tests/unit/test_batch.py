"""The batched engine (tturt.run.simulation.simulate_many, run_many's engine="batched"):
every lane is tturt.simulate of the same arguments to the bit, whatever the lane width,
over specs that mix every policy, law term, fault and condition."""
import math

import numpy as np
import pytest

import tturt
from tturt._ext import _core
from tturt.model.names import SWITCHING_POLICIES
from tturt.run import simulation
from tturt.run.simulation import simulate_many

ARRAYS = ("t", "eta", "nu", "alpha", "thrust", "configuration", "tilting", "dimless")


def mixed_runs(n, seed, t_end):
    """n simulate() argument sets drawn from every policy, preset, law term, fault, tilt
    hardware and water condition (seeded)."""
    rng = np.random.default_rng(seed)
    policies = list(SWITCHING_POLICIES)
    runs = []
    for i in range(n):
        kw = dict(eta0=[*rng.uniform(-0.5, 0.5, 3), *np.radians(rng.uniform(-30, 30, 3))],
                  eta_d=[*rng.uniform(-0.5, 0.5, 3), 0.0, math.radians(rng.choice([0.0, 20.0])),
                         math.radians(rng.uniform(-45, 45))],
                  tilt_duration=float(rng.choice([0.6, 1.5, 3.0])), t_end=t_end, seed=int(rng.integers(1 << 30)))
        kind = rng.integers(10)
        if kind == 0:
            kw["preset"] = str(rng.choice(["real-water", "real-water-tilt-control"]))
        else:
            kw["switching_policy"] = policies[i % len(policies)]
        if rng.random() < 0.5:
            kw["water"] = "realistic"
        if rng.random() < 0.2:
            kw["law_terms"] = {"integral_rate": 0.3, "restoring": bool(rng.integers(2)),
                               "observer_bandwidth": float(rng.choice([0.0, 2.0]))}
        if rng.random() < 0.15:
            kw["failed_thrusters"] = [int(rng.integers(4))]
        if rng.random() < 0.1:
            kw["controller_failed_thrusters"] = [int(rng.integers(4))]
        if rng.random() < 0.2:
            kw["tilt_control"] = True
            kw["tilt_allocation"] = str(rng.choice(["least-squares", "unharmful"]))
            kw["continuous_tilt"] = bool(rng.random() < 0.4)
        if rng.random() < 0.1:
            kw["restrict_xy_in_vertical"] = True
        if rng.random() < 0.1:
            kw["thrust_deadband"] = 1.0
        if rng.random() < 0.15:
            kw["current"] = [0.2, -0.1, 0.0]
            kw["current_variation"] = {"speed_std": 0.05, "direction_std": 0.3}
        if rng.random() < 0.1:
            kw["vehicle"] = "tturt-long"
        runs.append(kw)
    return runs


def assert_same(batched, scalar, what):
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(batched, name), getattr(scalar, name), err_msg=f"{what}: {name}")
    assert batched.switches == scalar.switches, what
    assert batched.rk4_steps == scalar.rk4_steps and batched.rollout_steps == scalar.rollout_steps, what
    assert batched.diverged_at == scalar.diverged_at, what
    assert str(batched.metrics()) == str(scalar.metrics()), what  # NaN offsets compare as text
    assert batched.spec == scalar.spec, what


@pytest.fixture(scope="module")
def mix():
    runs = mixed_runs(40, seed=11, t_end=5.0)
    return runs, [tturt.simulate(**kw) for kw in runs]


@pytest.mark.parametrize("lanes", [2, 4, 8, 0])
def test_every_lane_is_simulate_to_the_bit(mix, lanes):
    runs, expected = mix
    moved = sum(np.abs(r.eta[-1] - r.eta[0]).max() > 0.01 for r in expected)
    assert moved > 30  # the runs move: the comparison is not of resting vehicles
    for i, (got, want) in enumerate(zip(simulate_many(runs, lanes=lanes), expected)):
        assert_same(got, want, f"run {i} ({runs[i]}), {lanes} lanes")


def test_the_lanes_are_those_the_cpu_has():
    assert _core.batch_instruction_set() in ("avx512f", "avx2", "sse2")
    assert _core.batch_lanes() == {"avx512f": 8, "avx2": 4, "sse2": 2}[_core.batch_instruction_set()]


CAPPED_SCRIPT = """
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from test_batch import ARRAYS, mixed_runs
from tturt._ext import _core
from tturt.run.simulation import simulate_many
runs = mixed_runs(40, seed=11, t_end=5.0)
out = {}
for lanes in (1, 2, 4, 8):
    for i, r in enumerate(simulate_many(runs, lanes=lanes)):
        for name in ARRAYS:
            out[f"{lanes}-{i}-{name}"] = getattr(r, name)
np.savez(sys.argv[2], **out)
print(json.dumps([_core.batch_instruction_set(), _core.batch_lanes()]))
"""


def run_capped(max_isa, tmp_path, script=CAPPED_SCRIPT):
    import os
    import subprocess
    import sys
    from pathlib import Path

    env = {**os.environ, "TTURT_MAX_ISA": max_isa}
    done = subprocess.run([sys.executable, "-c", script, str(Path(__file__).parent), str(tmp_path / "runs.npz")],
                          env=env, capture_output=True, text=True, timeout=120)
    return done


def last_json(done):
    import json

    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


@pytest.mark.slow
def test_the_baseline_kernels_are_the_widest_ones_to_the_bit(mix, tmp_path):
    """TTURT_MAX_ISA=sse2 runs the portable kernels (the lanes' and the rollouts' packs) on
    a CPU that has wider ones: every lane at every width, and every scalar run, is the run
    of the widest set to the bit."""
    runs, expected = mix
    assert last_json(run_capped("sse2", tmp_path)) == ["sse2", 2]
    got = np.load(tmp_path / "runs.npz")
    for width in (1, 2, 4, 8):
        for i, want in enumerate(expected):
            for name in ARRAYS:
                np.testing.assert_array_equal(got[f"{width}-{i}-{name}"], getattr(want, name),
                                              err_msg=f"run {i}, {width} lanes on sse2: {name}")


@pytest.mark.slow
def test_max_isa_caps_at_the_cpus_set_and_refuses_other_names(tmp_path):
    script = ("import json, tturt; from tturt._ext import _core\n"
              "print(json.dumps([_core.batch_instruction_set(), _core.batch_lanes()]))")
    # No wider than the CPU's (this one's, whichever it is).
    assert last_json(run_capped("avx512f", tmp_path, script)) == [_core.batch_instruction_set(), _core.batch_lanes()]
    refused = ("import tturt\ntry:\n    tturt.simulate([0.1, 0, 0, 0, 0, 0], [0.0] * 6, t_end=0.1)\n"
               "except ValueError as exc:\n    print(exc)\n")
    done = run_capped("avx3", tmp_path, refused)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert "TTURT_MAX_ISA: must be sse2, avx2 or avx512f (or unset), got 'avx3'" in done.stdout


def test_run_many_batched_equals_scalar_and_resumes(tmp_path):
    specs = [tturt.RunSpec(**kw) for kw in mixed_runs(12, seed=3, t_end=4.0)]
    scalar = tturt.run_many(specs, engine="scalar", workers=2)
    batched = tturt.run_many(specs, engine="batched", workers=2, out=tmp_path / "runs")
    assert [str(o.metrics) for o in batched] == [str(o.metrics) for o in scalar]
    assert all(o.wall_time > 0 for o in batched)
    # A rerun takes every run from the folder and runs none.
    calls = []
    again = tturt.run_many(specs, engine="batched", out=tmp_path / "runs", progress=lambda d, t: calls.append(d))
    assert [str(o.metrics) for o in again] == [str(o.metrics) for o in scalar] and calls == []
    kept = tturt.run_many(specs[:3], engine="batched", keep_results=True)
    for spec, outcome in zip(specs[:3], kept):
        assert_same(outcome.result, spec.run(), repr(spec))


def test_bad_input_is_refused_with_its_name():
    runs = mixed_runs(3, seed=5, t_end=2.0)
    for lanes in (3, "4", True, 4.0):
        with pytest.raises(ValueError, match="lanes: must be 1, 2, 4 or 8"):
            simulate_many(runs, lanes=lanes)
    with pytest.raises(ValueError, match="lanes: must be 1, 2, 4 or 8"):
        _core.simulate_batch([], 3)  # the core's own check
    with pytest.raises(ValueError, match=r"runs\[1\] must be a mapping"):
        simulate_many([runs[0], ["eta0"]])
    with pytest.raises(ValueError, match=r"runs\[1\]: .*t_end"):
        simulate_many([runs[0], {**runs[1], "t_end": 0.005}])
    with pytest.raises(ValueError, match=r"runs\[0\]: simulate_many takes no progress"):
        simulate_many([{**runs[0], "progress": print}])
    with pytest.raises(ValueError, match="engine must be one of auto, batched, scalar"):
        tturt.run_many([tturt.RunSpec(**runs[0])], engine="simd")
    with pytest.raises(ValueError, match=r"runs\[0\]: must be \(plant, controller, eta0, eta_d, sim\)"):
        _core.simulate_batch([(1, 2)])
    # A careless caller's items: each named, with what it must be and what it was.
    plant, controller, eta0, eta_d, sim = simulation.prepare(**runs[0]).core_args
    with pytest.raises(TypeError, match=r"runs\[0\]: must be a tuple .* got int"):
        _core.simulate_batch([5])
    for index, bad, what in ((0, controller, "a PlantParams, got SwitchingController"),
                             (1, plant, "a SwitchingController, got PlantParams"),
                             (2, [0.0, 1.0], r"6 numbers \(eta0\), got list"),
                             (3, "level", r"6 numbers \(eta_d\), got str"),
                             (4, 7, "a SimulationParams, got int")):
        items = [plant, controller, eta0, eta_d, sim]
        items[index] = bad
        with pytest.raises(TypeError, match=rf"runs\[1\]\[{index}\]: must be {what}"):
            _core.simulate_batch([(plant, controller, eta0, eta_d, sim), tuple(items)])


@pytest.mark.slow
def test_a_thousand_mixed_specs_are_their_scalar_runs():
    """The issue's check: 1,000 mixed specs, each lane equal to its scalar run (the scalar
    engine: Simulate run by run, as lanes=1 runs them; the tests above hold that to
    tturt.simulate)."""
    args = [simulation.prepare(**kw, record_every=10).core_args for kw in mixed_runs(1000, seed=2026, t_end=2.5)]
    scalar, batched = _core.simulate_batch(args, 1), _core.simulate_batch(args, 0)
    for i, (got, want) in enumerate(zip(batched, scalar)):
        for name in ARRAYS:
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=f"run {i}: {name}")
        assert (got.switches, got.rk4_steps, got.rollout_steps, got.diverged_tick) == (
            want.switches, want.rk4_steps, want.rollout_steps, want.diverged_tick), f"run {i}"
        assert repr(got.metrics) == repr(want.metrics), f"run {i}"
        np.testing.assert_array_equal(got.metrics.steady_offset, want.metrics.steady_offset, err_msg=f"run {i}")
