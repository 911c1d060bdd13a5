"""Retunes the PD-SMC gains on the closed loop (issue 6, item 7).

Objective: over a training set of starts (the paper's scenario plus seeded random
starts) and tilt durations, the mean dimensionless error norm plus a penalty of 10
for each run that does not converge. The 18 decision variables are log-multipliers
of Table 1's Kp, Kd and P per DOF (Lambda and a keep Table 1's values); gains that
break eq. 18 score as infeasible. Minimised with scipy's Powell (derivative-free: the
objective is not smooth through the switching). Runs go through a thread pool (the
core releases the GIL).

    python tools/tune_gains.py --out python/tturt/gains/tuned.json

The result is validated on starts that were not tuned on (another seed), for the
policy given, and both sets' scores are written into the output file.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.optimize import minimize

import tturt
from tturt.simulation import random_starts

PENALTY = 10.0
TUNED = ("kp", "kd", "p")


def gains_of(x: np.ndarray) -> dict:
    base = tturt.Gains.table1()
    out = {"kp": base.kp, "kd": base.kd, "p": base.p, "lambda": base.lambda_, "a": base.a}
    for k, name in enumerate(TUNED):
        out[name] = (np.asarray(out[name]) * np.exp(x[6 * k:6 * k + 6])).tolist()
    return {k: list(map(float, v)) for k, v in out.items()}


def score(gains, starts, durations, pool, **options) -> float:
    eta_d = tturt.SCENARIOS["simulation"].eta_d

    def one(args):
        eta0, t_tilt = args
        try:
            r = tturt.simulate(eta0, eta_d, tilt_duration=t_tilt, gains=gains, **options)
        except ValueError:  # eq. 18 broken: infeasible, but finite for Powell's line search
            return 1e3
        return (r.mean_error_norm if math.isfinite(r.mean_error_norm) else 50.0) + (0.0 if r.converged else PENALTY)

    values = list(pool.map(one, [(s, t) for s in starts for t in durations]))
    return float(np.mean(values))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="gains JSON file to write")
    ap.add_argument("--durations", type=float, nargs="+", default=[1.5, 2.0, 3.0], help="s (default: 1.5 2 3)")
    ap.add_argument("--starts", type=int, default=6, help="random training starts besides the paper's (default 6)")
    ap.add_argument("--seed", type=int, default=100, help="training seed (default 100)")
    ap.add_argument("--validation-seed", type=int, default=200, help="held-out seed (default 200)")
    ap.add_argument("--validation-starts", type=int, default=50)
    ap.add_argument("--policy", default="rate-gate", help="switching policy while tuning (default rate-gate)")
    ap.add_argument("--validation-policy", default="predictive")
    ap.add_argument("--max-evaluations", type=int, default=700)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)

    paper = tturt.SCENARIOS["simulation"].eta0
    train = [np.asarray(paper)] + random_starts(args.starts, args.seed)
    held_out = random_starts(args.validation_starts, args.validation_seed)
    evaluations, best = 0, [math.inf, np.zeros(18)]
    start = time.perf_counter()
    with ThreadPoolExecutor(args.workers) as pool:
        def objective(x):
            nonlocal evaluations
            evaluations += 1
            value = score(gains_of(x), train, args.durations, pool, switching_policy=args.policy)
            if value < best[0]:
                best[0], best[1] = value, x.copy()
                print(f"[{evaluations:4d} {time.perf_counter() - start:6.1f} s] objective {value:.4f}",
                      file=sys.stderr, flush=True)
            return value

        initial = objective(np.zeros(18))
        try:
            minimize(objective, np.zeros(18), method="Powell",
                     bounds=[(-1.5, 1.5)] * 18, options={"maxfev": args.max_evaluations, "xtol": 1e-2, "ftol": 1e-3})
        except KeyboardInterrupt:
            print("interrupted: keeping the best gains so far", file=sys.stderr)
        gains = gains_of(best[1])
        report = {}
        for name, g in (("table1", None), ("tuned", gains)):
            for policy in (args.policy, args.validation_policy):
                report[f"{name}/{policy}/validation"] = score(g, held_out, args.durations, pool,
                                                              switching_policy=policy)
    result = {
        "description": "PD-SMC gains retuned on the closed loop by tools/tune_gains.py (eta order "
                       "[x, y, z, roll, pitch, yaw])",
        "gains": gains,
        "objective": {"table1_train": initial, "tuned_train": best[0], **report},
        "settings": {k: v for k, v in vars(args).items() if k != "out"},
        "evaluations": evaluations,
        "wall_time_s": round(time.perf_counter() - start, 1),
    }
    with open(args.out, "w") as f:
        json.dump(result, f, indent=2)
        f.write("\n")
    print(json.dumps(result["objective"], indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
