"""Measures the real-water targets over random cases: docs/real-water.md.

Each cell runs `--runs` cases (tturt.model.water.cases: a random start at rest to a random level
or pitched set point) in realistic water (tturt.model.water: 60 N thrusters with a 0.15 s lag, a
0.1-0.3 m/s current, a bottom-heavy CG, sensor noise, +-20 % model error), each case with
its own seed, for each variant and tilt duration. It reports per cell: converged, diverged,
the largest |roll| and |pitch| of any run, and the steady offsets of the converged runs
(|mean error| over the last 10 s, the largest position and angle DOF of each run: median
and worst). Then still water, random starts to random set points, for the presets.

    python tools/study_real_water.py [--runs 50] [--seed 7] [--json out.json] [--quick]
    python tools/study_real_water.py --envelope [--runs 20] [--figure docs/figures/current_envelope.png]
    python tools/study_real_water.py --gain-sets [--runs 50]
    python tools/study_real_water.py --slow-tilts [--runs 50]
    python tools/study_real_water.py --drift

--envelope measures the current envelope instead: for each preset, set-point kind and
tilt duration, the largest current speed held (converged) in at least 90 % of the runs,
every other condition realistic, the current's direction each case's own; it draws the
envelope against the tilting duration. --gain-sets runs the shipped gain sets (table1,
tuned, robust) with the predictive policy and the rate gate in still water and with real
thrusters alone (60 N, 0.15 s lag). --drift integrates the core's plant with the thrust off
from station in a current: how far one round trip of tilts carries the vehicle.

Check a result on a seed it was not looked at with: the shipped presets were chosen on
seed 1000's 20 cases.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from tqdm import tqdm

import measured
import tturt
from tturt.model.water import WATERS, cases

VARIANTS = {  # label: simulate() keywords
    "paper's rule, Table 1": {},
    "predictive, Table 1": {"switching_policy": "predictive"},
    "paper's rule + tilt_control": {"tilt_control": True},
    "preset real-water": {"preset": "real-water"},
    "preset real-water + tilt_control, unharmful": {"preset": "real-water", "tilt_control": True,
                                                    "tilt_allocation": "unharmful"},
    "preset real-water-tilt-control": {"preset": "real-water-tilt-control"},
}
REAL = [  # (setpoints, durations) per cell row
    ("level", (0.6, 1.5, 3.0)),
    ("pitched", (0.6, 1.5, 3.0)),
]
STILL_DURATIONS = (1.5, 2.0, 3.0, 4.0)


def run_case(kwargs: dict) -> dict:
    r = tturt.simulate(**kwargs, record_every=10)
    attitude = np.degrees(np.abs(r.eta[:, 3:5])).max() if len(r.t) else math.inf
    offsets = np.asarray(r.metrics()["steady_offset"] or [math.nan] * 6)  # of every tick, by the core
    return {"converged": r.converged, "diverged": r.diverged, "max_tilt_deg": float(attitude),
            "offset_cm": float(offsets[:3].max() * 100), "offset_deg": float(np.degrees(offsets[3:].max()))}


def cell(label: str, options: dict, setpoints: str, duration: float, runs: int, seed: int, water: str,
         pool: ThreadPoolExecutor) -> dict:
    work = [dict(c, water=water, tilt_duration=duration, **options) for c in cases(runs, seed, setpoints)]
    results = list(pool.map(run_case, work))
    conv = [r for r in results if r["converged"]]
    out = {"variant": label, "water": water, "setpoints": setpoints, "tilt_duration": duration, "runs": runs,
           "converged": len(conv), "diverged": sum(r["diverged"] for r in results),
           "max_tilt_deg": max(r["max_tilt_deg"] for r in results)}
    for key in ("offset_cm", "offset_deg"):
        values = [r[key] for r in conv]
        out[key] = [float(np.median(values)), float(np.max(values))] if values else None
    return out


ENVELOPE_SPEEDS = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3)
ENVELOPE_DURATIONS = (0.6, 1.0, 1.5, 2.0, 3.0)
ENVELOPE_SHARE = 0.9


def at_speed(case: dict, speed: float) -> dict:
    """A realistic case with its current's speed set to `speed` (its direction kept)."""
    drawn = WATERS["realistic"].conditions(case["seed"])
    n, e, _ = drawn["current"]
    norm = math.hypot(n, e)
    drawn["current"] = [speed * n / norm, speed * e / norm, 0.0]
    return {**case, **drawn}


def envelope(variants: dict, runs: int, seed: int, pool: ThreadPoolExecutor) -> list[dict]:
    """Converged share per (variant, set points, duration, speed), and the envelope."""
    rows = []
    jobs = [(label, opts, sp, T) for label, opts in variants.items() for sp in ("level", "pitched")
            for T in ENVELOPE_DURATIONS]
    for label, opts, sp, T in tqdm(jobs, desc="envelope", file=sys.stderr):
        work = [dict(at_speed(c, v), tilt_duration=T, record_every=0, **opts)
                for v in ENVELOPE_SPEEDS for c in cases(runs, seed, sp)]
        done = list(pool.map(lambda kw: tturt.simulate(**kw).converged, work))
        shares = [float(np.mean(done[i * runs:(i + 1) * runs])) for i in range(len(ENVELOPE_SPEEDS))]
        held = [v for v, share in zip(ENVELOPE_SPEEDS, shares) if share >= ENVELOPE_SHARE]
        limit = max(held) if held else None  # the largest speed held (the shares need not fall with speed)
        rows.append({"variant": label, "setpoints": sp, "tilt_duration": T, "speeds": list(ENVELOPE_SPEEDS),
                     "converged_share": shares, "envelope": limit, "held": held})
    return rows


def envelope_figure(rows: list[dict], runs: int, seed: int, path: str) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 4.2))
    ax = fig.add_subplot()
    styles = {"level": "-", "pitched": "--"}
    for label in dict.fromkeys(r["variant"] for r in rows):
        for sp in ("level", "pitched"):
            mine = [r for r in rows if r["variant"] == label and r["setpoints"] == sp]
            xs = [r["tilt_duration"] for r in mine]
            ys = [np.nan if r["envelope"] is None else r["envelope"] for r in mine]
            line, = ax.plot(xs, ys, styles[sp], marker="o", label=f"{label}, {sp}")
            none = [x for x, r in zip(xs, mine) if r["envelope"] is None]  # not even still current
            ax.plot(none, [-0.008] * len(none), "x", color=line.get_color(), clip_on=False)
    ax.axhspan(0.1, 0.3, color="0.9", zorder=0, label="realistic currents")
    ax.set_xlabel("tilting duration T_tilt, s")
    ax.set_ylabel(f"largest current held in >= {ENVELOPE_SHARE:.0%} of runs, m/s")
    ax.set_ylim(-0.012, max(ENVELOPE_SPEEDS) + 0.02)
    ax.set_title(f"Current envelope in real water ({runs} cases per point, seed {seed}); "
                 "x on the axis: no speed held", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


GAIN_SET_POLICIES = ("predictive", "rate-gate")
GAIN_SET_DURATIONS = (1.5, 3.0)


def gain_sets(runs: int, seed: int, pool: ThreadPoolExecutor) -> None:
    """The shipped gain sets (PD-SMC, no preset) in still water and with real thrusters
    (60 N, 0.15 s lag) alone: converged (diverged) over random level cases."""
    print(f"Gain sets, {runs} random level cases per cell, seed {seed}: converged (diverged).\n")
    print("| water | gains | policy | " + " | ".join(f"{T:g} s" for T in GAIN_SET_DURATIONS) + " |")
    print("|---|---|---|" + "---|" * len(GAIN_SET_DURATIONS))
    for water in ("still", "real-thrusters"):
        for gains in tturt.model.library.GAIN_SETS:
            for policy in GAIN_SET_POLICIES:
                row = []
                for T in GAIN_SET_DURATIONS:
                    work = [dict(c, water=water, gains=gains, switching_policy=policy, tilt_duration=T,
                                 record_every=0) for c in cases(runs, seed, "level")]
                    done = list(pool.map(lambda kw: tturt.simulate(**kw), work))
                    row.append(fmt({"runs": runs, "converged": sum(r.converged for r in done),
                                    "diverged": sum(r.diverged for r in done)}))
                print(f"| {water} | {gains} | {policy} | " + " | ".join(row) + " |", flush=True)


SLOW_TILT_POLICIES = ("paper", "rate-gate", "predictive")
SLOW_TILT_DURATIONS = (1.5, 4.0)


def slow_tilts(runs: int, seed: int, pool: ThreadPoolExecutor) -> None:
    """Thrust while rotating, on slow tilts: each policy (PD-SMC, Table 1) with and without
    tilt_control (least squares, then unharmful, while tilting), in still water (ideal
    thrusters, CG at the CB, so roll and pitch are neutral), random level cases; then the
    tilt-control preset (continuous tilt)."""
    print(f"Slow tilts in still water, {runs} random level cases per cell, seed {seed}: converged (diverged).\n")
    print("| variant | " + " | ".join(f"{T:g} s" for T in SLOW_TILT_DURATIONS) + " |")
    print("|---|" + "---|" * len(SLOW_TILT_DURATIONS))
    rows = [(f"{p}, thrust off while tilting", {"switching_policy": p}) for p in SLOW_TILT_POLICIES]
    rows += [(f"{p} + tilt_control", {"switching_policy": p, "tilt_control": True}) for p in SLOW_TILT_POLICIES]
    rows += [(f"{p} + tilt_control, unharmful", {"switching_policy": p, "tilt_control": True,
                                                 "tilt_allocation": "unharmful"}) for p in SLOW_TILT_POLICIES]
    rows += [("preset real-water-tilt-control", {"preset": "real-water-tilt-control"})]
    for label, opts in rows:
        row = []
        for T in SLOW_TILT_DURATIONS:
            work = [dict(c, water="still", tilt_duration=T, record_every=0, **opts) for c in cases(runs, seed, "level")]
            done = list(pool.map(lambda kw: tturt.simulate(**kw), work))
            row.append(fmt({"runs": runs, "converged": sum(r.converged for r in done),
                            "diverged": sum(r.diverged for r in done)}))
        print(f"| {label} | " + " | ".join(row) + " |", flush=True)


DRIFT_SPEEDS = (0.1, 0.2, 0.3)
DRIFT_DURATIONS = (0.6, 1.0, 1.5, 2.0, 3.0)


def thrust_off_drift(current_body: tuple, seconds: float) -> np.ndarray:
    """The pose reached by TTURT (the core's plant, still water's hull) after `seconds` with
    the thrust off, from at rest over the ground (holding station) in a current given in
    its body axes (yaw 0: NED = body)."""
    params = tturt._core.PlantParams()
    params.disturbance.current_ned = np.asarray(current_body, float)
    plant, state, dt = tturt._core.Plant(params), tturt._core.PlantState(), 1e-3
    for k in range(round(seconds / dt)):
        plant.step(state, np.zeros(4), k * dt, dt)
    return np.asarray(state.eta)


def drift() -> None:
    """How far a round trip of thrust-off tilts (2 T_tilt, no time at all in the other
    configuration) carries a vehicle holding station in a current: surge and sway with
    the current ahead and abeam, yaw with it at 45 deg (the Munk moment's worst)."""
    print("Drift over one round trip of thrust-off tilts (2 T_tilt), from station in a current "
          "(the core's plant, TTURT, CG at the CB): surge / sway in cm, current ahead / abeam; "
          "yaw in deg, current at 45 deg. The band is +-10 cm and +-10 deg.\n")
    print("| current | " + " | ".join(f"T_tilt {T:g} s" for T in DRIFT_DURATIONS) + " |")
    print("|---|" + "---|" * len(DRIFT_DURATIONS))
    for U in DRIFT_SPEEDS:
        cells = []
        for T in DRIFT_DURATIONS:
            surge = thrust_off_drift((U, 0, 0), 2 * T)[0]
            sway = thrust_off_drift((0, U, 0), 2 * T)[1]
            yaw = thrust_off_drift((U / math.sqrt(2), U / math.sqrt(2), 0), 2 * T)[5]
            cells.append(f"{surge * 100:.1f} / {sway * 100:.1f} cm, {math.degrees(abs(yaw)):.1f} deg")
        print(f"| {U:g} m/s | " + " | ".join(cells) + " |", flush=True)


def fmt(c: dict) -> str:
    pct = 100.0 * c["converged"] / c["runs"]
    text = f"{pct:.0f} %"
    if c["diverged"]:
        text += f" ({c['diverged']} div.)"
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50, help="cases per cell")
    ap.add_argument("--seed", type=int, default=7, help="seed of the cases")
    ap.add_argument("--json", help="write every cell to this file")
    ap.add_argument("--quick", action="store_true", help="10 runs per cell, presets only")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--variants", nargs="+", metavar="LABEL", help=f"only these of {list(VARIANTS)}")
    ap.add_argument("--envelope", action="store_true", help="measure the current envelope of the presets")
    ap.add_argument("--figure", default="current_envelope.png", help="--envelope: the figure's file")
    ap.add_argument("--gain-sets", action="store_true", help="the shipped gain sets with real thrusters")
    ap.add_argument("--slow-tilts", action="store_true", help="thrust while rotating on slow tilts, still water")
    ap.add_argument("--drift", action="store_true", help="how far a round trip of thrust-off tilts drifts, in a current")
    ap.add_argument("--write-docs", action="store_true",
                    help="also write the tables to docs/measured/ (the pages include them)")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error("--runs must be >= 1")
    name = None
    if args.write_docs:
        name = ("real-water-drift" if args.drift else "real-water-slow-tilts" if args.slow_tilts else "real-water-gain-sets" if args.gain_sets else
                "real-water-envelope" if args.envelope else f"real-water-seed{args.seed}")
    with measured.recorded(name, argv):
        return run_mode(ap, args)


def run_mode(ap, args) -> int:
    if args.drift:
        drift()
        return 0
    if args.slow_tilts:
        with ThreadPoolExecutor(args.workers) as pool:
            slow_tilts(args.runs, args.seed, pool)
        return 0
    if args.gain_sets:
        with ThreadPoolExecutor(args.workers) as pool:
            gain_sets(args.runs, args.seed, pool)
        return 0
    if args.envelope:
        presets = {k: v for k, v in VARIANTS.items() if k.startswith("preset") and (not args.variants or
                                                                                    k in args.variants)}
        start = time.perf_counter()
        with ThreadPoolExecutor(args.workers) as pool:
            rows = envelope(presets, args.runs, args.seed, pool)
        print(f"Current envelope, {args.runs} cases per point, seed {args.seed} "
              f"({time.perf_counter() - start:.0f} s): the largest current held in >= 90 % of runs.\n")
        print("| preset, set points | " + " | ".join(f"{T:g} s" for T in ENVELOPE_DURATIONS) + " |")
        print("|---|" + "---|" * len(ENVELOPE_DURATIONS))
        for label in presets:
            for sp in ("level", "pitched"):
                mine = [r for r in rows if r["variant"] == label and r["setpoints"] == sp]
                print(f"| {label}, {sp} | " + " | ".join("none" if r["envelope"] is None else f"{r['envelope']:g} m/s"
                                                         for r in mine) + " |")
        envelope_figure(rows, args.runs, args.seed, args.figure)
        print(f"wrote {args.figure}", file=sys.stderr)
        if args.json:
            with open(args.json, "w") as f:
                json.dump({"runs": args.runs, "seed": args.seed, "envelope": rows}, f, indent=1)
        return 0
    runs = 10 if args.quick else args.runs
    variants = {k: v for k, v in VARIANTS.items() if not args.quick or k.startswith("preset")}
    if args.variants:
        unknown = sorted(set(args.variants) - set(VARIANTS))
        if unknown:
            ap.error(f"--variants: unknown {unknown}; choose from {list(VARIANTS)}")
        variants = {k: v for k, v in variants.items() if k in args.variants}
    jobs = [(label, opts, sp, T, "realistic") for sp, durations in REAL for T in durations
            for label, opts in variants.items()]
    jobs += [(label, opts, "level", T, "still") for T in STILL_DURATIONS
             for label, opts in variants.items() if label.startswith("preset")]
    cells = []
    start = time.perf_counter()
    with ThreadPoolExecutor(args.workers) as pool:
        for label, opts, sp, T, water in tqdm(jobs, desc="cells", file=sys.stderr):
            cells.append(cell(label, opts, sp, T, runs, args.seed, water, pool))
    elapsed = time.perf_counter() - start
    print(f"Real water, {runs} cases per cell, seed {args.seed} ({elapsed:.0f} s).\n")
    for water in ("realistic", "still"):
        for sp in ("level", "pitched"):
            rows = [c for c in cells if c["water"] == water and c["setpoints"] == sp]
            if not rows:
                continue
            durations = sorted({c["tilt_duration"] for c in rows})
            print(f"#### {water} water, {sp} set points: converged (diverged)\n")
            print("| variant | " + " | ".join(f"{T:g} s" for T in durations) +
                  " | max roll/pitch | offset medians, " + " / ".join(f"{T:g}" for T in durations) + " s |")
            print("|---|" + "---|" * (len(durations) + 2))
            for label in variants:
                row = [c for c in rows if c["variant"] == label]
                if not row:
                    continue
                by_t = {c["tilt_duration"]: c for c in row}
                # Each duration's median over its converged runs (of each run's largest position and
                # angle DOF): "-" where none converged.
                cm = " / ".join(f"{by_t[T]['offset_cm'][0]:.1f}" if by_t[T]["offset_cm"] else "-" for T in durations)
                deg = " / ".join(f"{by_t[T]['offset_deg'][0]:.1f}" if by_t[T]["offset_deg"] else "-" for T in durations)
                off_text = f"{cm} cm, {deg} deg"
                print(f"| {label} | " + " | ".join(fmt(by_t[T]) for T in durations) +
                      f" | {max(c['max_tilt_deg'] for c in row):.0f} deg | {off_text} |")
            print()
    if all(label in variants for label in PRESETS.values()):
        targets_table(cells)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"runs": runs, "seed": args.seed, "cells": cells}, f, indent=1)
    return 0


PRESETS = {"thrust off": "preset real-water", "tilt control": "preset real-water-tilt-control"}
TARGETS = [  # (case, preset, water, set points, durations, target text)
    ("level, `real-water`, 0.6 / 1.5 / 3.0 s", "thrust off", "realistic", "level", (0.6, 1.5, 3.0), "95 / 85 / 60 %"),
    ("level, `real-water-tilt-control`", "tilt control", "realistic", "level", (0.6, 1.5, 3.0), "98 / 95 / 90 %"),
    ("pitched, `real-water-tilt-control`", "tilt control", "realistic", "pitched", (0.6, 1.5, 3.0), "95 / 90 / 75 %"),
    ("pitched, `real-water`, 0.6 s", "thrust off", "realistic", "pitched", (0.6,), "60 %"),
]


def targets_table(cells: list[dict]) -> None:
    """The issue's targets against this run's cells (the presets')."""
    def find(preset, water, sp, T):
        return next(c for c in cells if c["variant"] == PRESETS[preset] and c["water"] == water
                    and c["setpoints"] == sp and c["tilt_duration"] == T)

    def share(c):
        return f"{100.0 * c['converged'] / c['runs']:.0f}"

    print("#### Against the targets\n")
    print("| case | target | measured |")
    print("|---|---|---|")
    for case, preset, water, sp, durations, target in TARGETS:
        print(f"| {case} | {target} | " + " / ".join(share(find(preset, water, sp, T)) for T in durations) + " % |")
    for label, key in (("diverged, any real-water cell", "diverged"), ("largest roll or pitch of any run", "max_tilt_deg")):
        parts = []
        for preset in PRESETS:
            mine = [c for c in cells if c["variant"] == PRESETS[preset] and c["water"] == "realistic"]
            value = sum(c[key] for c in mine) if key == "diverged" else f"{max(c[key] for c in mine):.0f} deg"
            parts.append(f"{preset}: {value}" + (f" of {sum(c['runs'] for c in mine)} runs" if key == "diverged" else ""))
        print(f"| {label} | {'0' if key == 'diverged' else '60 deg'} | " + "; ".join(parts) + " |")
    for sp in ("level", "pitched"):
        parts = []
        for preset in PRESETS:
            mine = sorted((c for c in cells if c["variant"] == PRESETS[preset] and c["water"] == "realistic"
                           and c["setpoints"] == sp), key=lambda c: c["tilt_duration"])
            parts.append(f"{preset}: " + ", ".join(f"{c['offset_cm'][0]:.1f} cm {c['offset_deg'][0]:.1f} deg"
                                                   if c["offset_cm"] else "none converged" for c in mine))
        durations = " / ".join(f"{T:g}" for T in sorted({c["tilt_duration"] for c in cells if c["water"] == "realistic"}))
        print(f"| mean offset over the last 10 s, median of the converged runs, {sp}, {durations} s | 1 cm, 1 deg | "
              + "; ".join(parts) + " |")
    parts = []
    for preset in PRESETS:
        mine = sorted((c for c in cells if c["variant"] == PRESETS[preset] and c["water"] == "still"),
                      key=lambda c: c["tilt_duration"])
        parts.append(f"{preset}: " + " / ".join(share(c) for c in mine) + " %")
    durations = " / ".join(f"{T:g}" for T in STILL_DURATIONS)
    print(f"| still water, random starts, {durations} s | 98 % | " + "; ".join(parts) + " |\n")


if __name__ == "__main__":
    sys.exit(main())
