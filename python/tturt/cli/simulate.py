"""`tturt simulate`: one closed-loop run, its figure, report and files."""
from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path


from ..model.names import CONTROLLERS, SWITCHING_FUNCTIONS
from ..run.runs import to_json
from .args import (check_output_file, default, given, simulate_default)
from .common import (add_force_option, add_plant_options, add_policy_options, add_restrict_option,
                     add_scenario_options, add_water_option, output_session, spec_from_args, EXIT_OK,
                     EXIT_NOT_CONVERGED)


LONG_RUN_NOTE = 10.0  #: s of estimated wall time from which simulate shows a progress bar


def _long_run_progress(spec, record_every: int = 1):
    """A progress bar for a long single run (estimated from a 2 s sample run of the same
    specification, metrics only), else None."""
    from tqdm import tqdm

    from .._ext import _core

    scenario = spec.scenario_of()
    t_end, control_period = scenario.simulation.t_end, scenario.controller.control_period
    if not (math.isfinite(t_end) and math.isfinite(t_end / control_period)):
        return None  # the run itself refuses it, naming the option
    # about 2 s of the run, a whole number of control periods (the run's own rule)
    sample = min(t_end, max(1, round(2.0 / control_period)) * control_period)
    if t_end <= 10.0 * sample:
        return None
    ticks = math.ceil(t_end / control_period - 1e-9)
    if record_every > 0 and math.ceil(ticks / record_every) * _core.RECORD_BYTES_PER_TICK > _core.MAX_RECORD_BYTES:
        return None  # the core refuses it at once, with the size it would need
    start = time.perf_counter()
    spec.replace(t_end=sample).run(record_every=0)
    estimate = (time.perf_counter() - start) * t_end / sample
    if estimate < LONG_RUN_NOTE:
        return None
    bar = tqdm(total=ticks, desc=f"simulate (about {estimate:.0f} s)", unit="tick", unit_scale=True,
               file=sys.stderr, smoothing=0.1)

    def progress(done, total):
        bar.update(done - bar.n)

    progress.bar = bar
    return progress


def run_document(spec, result) -> dict:
    """What `tturt simulate --json` (and --out's metrics.json) writes: the run's spec (its
    fields, as RunSpec.to_dict), its complete scenario (every parameter: vehicle, limits,
    thrust lag, current, noise and seed, failed thrusters, gains, ...) and its metrics.
    `tturt simulate --scenario FILE` and tturt.RunSpec.load rerun it exactly."""
    from .._version import __version__
    from ..run.runs import SCHEMA_VERSION, SIMULATE_REPORT_KIND

    # The spec's fields that are None (simulate's "the scenario's") are left out: the
    # complete scenario beside them says what they were, and a reader finds no null.
    fields = {k: v for k, v in spec.to_dict().items() if v is not None}
    return {"kind": SIMULATE_REPORT_KIND, "schema_version": SCHEMA_VERSION, "tturt_version": __version__,
            **fields, "scenario": to_json(spec.scenario_of().to_dict()), **to_json(result.metrics())}


def write_simulate_outputs(out: Path, spec, result, document: dict) -> list[Path]:
    """--out DIR: trajectory.npz and trajectory.csv (the recorded rows), metrics.json (the
    run's document) and scenario.yaml (the run's scenario file)."""
    from ..files.export import write_trajectory

    written = []
    if len(result.t):
        written += write_trajectory(out, result)
    with open(out / "metrics.json", "w") as f:
        json.dump(document, f, indent=2)
    written += [out / "metrics.json", spec.save(out / "scenario.yaml")]
    return written


def cmd_simulate(args) -> int:
    with output_session(args.out, "tturt simulate", args.force):
        return _simulate(args)


def _simulate(args) -> int:
    if args.out:
        if not given(args.plot):  # the figure goes with the rest
            args.plot = "" if args.record_every == 0 else str(Path(args.out) / "run.png")
    for option, path in (("--plot", args.plot), ("--json", args.json), ("--write-spec", args.write_spec)):
        check_output_file(path, option)  # before the run, not after it
    if args.record_every == 0 and args.plot:
        raise ValueError("--record-every 0 records no trajectory to plot: give --plot '' too")
    spec = spec_from_args(args)
    if args.write_spec:
        print(f"wrote {spec.save(args.write_spec)}")
    progress = None if args.quiet else _long_run_progress(spec, args.record_every)
    try:
        result = spec.run(record_every=args.record_every, progress=progress)
    finally:
        if progress is not None:
            progress.bar.close()
    metrics = result.metrics()
    print(json.dumps(to_json(metrics), indent=2))
    document = run_document(spec, result) if args.json or args.out else None
    if args.json:
        with open(args.json, "w") as f:
            json.dump(document, f, indent=2)
    if args.out:
        for path in write_simulate_outputs(Path(args.out), spec, result, document):
            print(f"wrote {path}")
        if not len(result.t):
            print("tturt simulate: --record-every 0 kept no trajectory: the metrics and the scenario only",
                  file=sys.stderr)
    if args.plot:
        from ..studies import plots  # matplotlib (0.3 s of import) only when a figure is wanted

        scenario = spec.scenario_of().to_dict()
        controller = scenario["controller"]
        title = (f"{plots.LABELS[controller['law']]}, {controller['policy']['name']} switching, tilting duration "
                 f"{controller['tilt_duration'] * 1000:.0f} ms ({'converged' if result.converged else 'not converged'})")
        fig = plots.run_plot(result, title, scenario["eta_d"])
        fig.savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")
    if not result.converged:
        why = (f"diverged at t = {result.diverged_at:g} s" if result.diverged_at is not None
               else f"not converged (final max |d| = {result.final_max_dimless:.3g})")
        print(f"tturt simulate: {why}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return EXIT_OK


def _add_simulate_parser(sub) -> None:
    """`tturt simulate`: one closed-loop run."""
    p = sub.add_parser("simulate", help="one closed-loop run, with a figure")
    add_scenario_options(p, "start and set point (and CG offset), or the whole run")
    p.add_argument("--eta0", type=float, nargs=6, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                   help="start pose: m and degrees (default: the scenario's)")
    p.add_argument("--eta-d", type=float, nargs=6, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                   help="set point: m and degrees (default: the scenario's)")
    p.add_argument("--controller", choices=sorted(CONTROLLERS), default=simulate_default("controller"))
    p.add_argument("--tilt-duration", type=float, default=simulate_default("tilt_duration"), help="s")
    p.add_argument("--t-end", type=float, default=simulate_default("t_end"), help="s")
    p.add_argument("--control-period", type=float, default=simulate_default("control_period"), help="s")
    p.add_argument("--step", type=float, default=simulate_default("step"), help="RK4 step, s")
    p.add_argument("--switching-function", choices=sorted(SWITCHING_FUNCTIONS),
                   default=simulate_default("switching_function"))
    add_plant_options(p)
    p.add_argument("--controller-failed", type=int, nargs="*", default=default([]), metavar="I",
                   help="thrusters the controller knows have failed and leaves out of the allocation, 0..3")
    p.add_argument("--nu-noise", type=float, nargs=2, metavar=("M_S", "DEG_S"),
                   help="sensor noise std on nu: m/s and deg/s (default: none)")
    p.add_argument("--seed", type=int, default=simulate_default("seed"))
    p.add_argument("--quiet", action="store_true", help="no progress bar for a long run")
    p.add_argument("--record-every", type=int, default=1, metavar="N",
                   help="keep every Nth control tick's row (0: the metrics alone, no figure); for long runs")
    p.add_argument("--plot", default=default("tturt_simulate.png"), metavar="FILE",
                   help="figure, a file name (a folder is refused; '' for none; with --out: DIR/run.png)")
    p.add_argument("--json", metavar="FILE", help="write the run's spec, its complete scenario and its metrics "
                   "(--scenario FILE reruns it)")
    p.add_argument("--out", metavar="DIR", help="write trajectory.npz, trajectory.csv, metrics.json (as --json), "
                   "scenario.yaml and run.png here")
    add_force_option(p)
    p.add_argument("--spec", metavar="FILE", help="the same as --scenario FILE (a scenario file, or a run "
                   "specification of tturt 0.1)")
    p.add_argument("--write-spec", metavar="FILE", help="write the run's scenario file (YAML; .json: JSON) before "
                   "running it: every parameter of the run, for --scenario, tturt-sim --config, RunSpec.load")
    add_restrict_option(p)
    add_policy_options(p)
    add_water_option(p)
    p.set_defaults(func=cmd_simulate)
