"""Measures the switching policies' targets (docs/beyond-the-paper.md).

  1. the paper's scenario at every tilt duration, per policy (converged, mean error norm);
  2. random starts: positions uniform within +-0.5 m, angles within +-30 deg, at rest,
     the paper's set point, at 1.5, 2.0, 3.0 (and the 4.0 s stretch) seconds of tilting,
     nominal and with +-20 % model error (uniform per-DOF factors on M and D);
  3. chatter at rest: switches in the last 20 s of the paper scenario, with and without
     sensor noise (0.005 m, 0.5 deg);
  4. failed thrusters: one failed, and 0 and 2, known to the controller.

    python tools/study_policies.py [--starts 50] [--seed 1] [--json study.json] [--variants LABEL ...] [--write-docs]

The seeds of the random starts and model errors are options: check a result on seeds it
was not tuned on (the shipped gains were tuned on seed 100).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import measured  # tools/measured.py, beside this script
import tturt
from tturt.run.simulation import random_model_errors, random_starts

SIM = tturt.SCENARIOS["simulation"]
DURATIONS = (0.3, 0.6, 0.9, 1.2, 1.5, 2.0, 2.5, 3.0, 3.5)
NOISE = [0.005] * 3 + [math.radians(0.5)] * 3
VARIANTS = {  # label: simulate() keywords
    "PD-SMC paper": dict(switching_policy="paper"),
    "PD-SMC rate-gate": dict(switching_policy="rate-gate"),
    "PD-SMC predictive": dict(switching_policy="predictive"),
    "PD-SMC predictive, tuned gains": dict(switching_policy="predictive", gains="tuned"),
    "PD-SMC rate-gate, tuned gains": dict(switching_policy="rate-gate", gains="tuned"),
    "PD-SMC paper + tilt control": dict(switching_policy="paper", tilt_control=True),
}


#: The docs' names of the variants.
DOCS_LABELS = {"PD-SMC paper": "paper's rule", "PD-SMC rate-gate": "rate gate (Table 1)",
               "PD-SMC predictive": "predictive (Table 1)", "PD-SMC predictive, tuned gains": "predictive (tuned)",
               "PD-SMC rate-gate, tuned gains": "rate gate (tuned)", "PD-SMC paper + tilt control":
               "tilt control (paper's rule)"}


def docs_tables(report: dict) -> str:
    """Random starts' convergence rates, and the switches at rest, as docs/beyond-the-paper.md shows them."""
    keys = list(next(iter(report["random"].values())))
    head = ["policy"] + [k.replace(" +-20%", " s ±20 %") if "+-" in k else f"{k} s" for k in keys]
    lines = [f"Random starts: {report['starts']} starts, seed {report['seed']} (model errors: seed "
             f"{report['seed'] + 1000}), convergence rate.", "", "| " + " | ".join(head) + " |",
             "|" + "---|" * len(head)]
    for label, cells in report["random"].items():
        lines.append(f"| {DOCS_LABELS.get(label, label)} | " +
                     " | ".join(f"{100 * cells[k]['convergence_rate']:.0f} %" for k in keys) + " |")
    lines += ["", "Switches in the last 20 s of the paper's scenario, without / with sensor noise (0.005 m, "
              "0.5 deg, seed 1), fewest and most over the nine tilt durations:", "",
              "| policy | without noise | with noise |", "|---|---|---|"]
    for label, row in report["chatter"].items():
        quiet, noisy = [a for a, _ in row.values()], [b for _, b in row.values()]
        lines.append(f"| {DOCS_LABELS.get(label, label)} | {min(quiet)}-{max(quiet)} | {min(noisy)}-{max(noisy)} |")
    return "\n".join(lines)


def switches_after(result, t0):
    c = result.configuration[result.t >= t0 - 1e-9].astype(int)
    return int(np.count_nonzero(np.diff(c)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--starts", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1, help="seed of the random starts (model errors: seed + 1000)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS), metavar="LABEL")
    ap.add_argument("--json", help="write every number here")
    ap.add_argument("--write-docs", action="store_true",
                    help="also write the random-starts and chatter tables of docs/beyond-the-paper.md "
                         "(docs/measured/policies-random-starts.md)")
    args = ap.parse_args(argv)

    report: dict = {"starts": args.starts, "seed": args.seed, "paper": {}, "random": {}, "chatter": {}, "failed": {}}
    start = time.perf_counter()
    pool = ThreadPoolExecutor(args.workers)

    def run(kw):
        eta0 = kw.pop("eta0", SIM.eta0)
        return tturt.simulate(eta0, SIM.eta_d, **kw)

    print("1. Paper scenario: converged / mean error norm", flush=True)
    for label in args.variants:
        runs = list(pool.map(run, [dict(VARIANTS[label], tilt_duration=t) for t in DURATIONS]))
        report["paper"][label] = {f"{t:g}": {"converged": r.converged, "mean_error_norm": r.mean_error_norm}
                                  for t, r in zip(DURATIONS, runs)}
        print(f"  {label:32s} " + " ".join(f"{t:g}:{'Y' if r.converged else 'N'}{r.mean_error_norm:.2f}"
                                         for t, r in zip(DURATIONS, runs)), flush=True)

    print(f"2. Random starts ({args.starts}, seed {args.seed}): convergence rate", flush=True)
    starts = random_starts(args.starts, args.seed)
    errors = random_model_errors(args.starts, args.seed + 1000)
    for label in args.variants:
        cells = {}
        for model_error in (False, True):
            for t in (1.5, 2.0, 3.0, 4.0):
                runs = list(pool.map(run, [dict(VARIANTS[label], tilt_duration=t, eta0=s,
                                                model_error=e if model_error else None)
                                           for s, e in zip(starts, errors)]))
                norms = [r.mean_error_norm for r in runs]
                key = f"{t:g}{' +-20%' if model_error else ''}"
                cells[key] = {"convergence_rate": float(np.mean([r.converged for r in runs])),
                              "median_error_norm": float(np.median(norms)),
                              "failed_starts": [i for i, r in enumerate(runs) if not r.converged]}
        report["random"][label] = cells
        print(f"  {label:32s} " + "  ".join(f"{k}: {v['convergence_rate'] * 100:.0f}%" for k, v in cells.items()),
              flush=True)

    print("3. Switches in the last 20 s of the paper scenario (no noise / noise)", flush=True)
    for label in args.variants:
        row = {}
        for t in DURATIONS:
            quiet, noisy = pool.map(run, [dict(VARIANTS[label], tilt_duration=t),
                                          dict(VARIANTS[label], tilt_duration=t, eta_noise_std=NOISE, seed=1)])
            row[f"{t:g}"] = [switches_after(quiet, 40.0), switches_after(noisy, 40.0)]
        report["chatter"][label] = row
        print(f"  {label:32s} " + " ".join(f"{k}:{a}/{b}" for k, (a, b) in row.items()), flush=True)

    print("4. Failed thrusters known to the controller (paper scenario, 0.6 s and 1.5 s)", flush=True)
    for failed in ([0], [1], [0, 2], [0, 1]):
        for label in ("PD-SMC paper", "PD-SMC predictive"):
            for t in (0.6, 1.5):
                r = run(dict(VARIANTS[label], tilt_duration=t, failed_thrusters=failed,
                             controller_failed_thrusters=failed))
                blind = run(dict(VARIANTS[label], tilt_duration=t, failed_thrusters=failed))
                d = r.dimless[-1]
                entry = {"converged": r.converged, "final_max_dimless": r.final_max_dimless,
                         "final_dimless": d.tolist(), "unaware_final_max_dimless": blind.final_max_dimless}
                report["failed"][f"{failed} {label} {t:g}"] = entry
                print(f"  failed {failed!s:7s} {label:18s} {t:g} s: converged {r.converged!s:5s} final max |d| "
                      f"{r.final_max_dimless:6.2f} (controller unaware: {blind.final_max_dimless:6.2f}); "
                      f"final |d| = {np.round(d, 2).tolist()}", flush=True)
    report["wall_time_s"] = round(time.perf_counter() - start, 1)
    print(f"{report['wall_time_s']} s")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1, default=float)
    if args.write_docs:
        measured.write("policies-random-starts", docs_tables(report), argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
