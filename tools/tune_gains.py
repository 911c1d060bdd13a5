"""Retunes the PD-SMC gains: a thin wrapper of `tturt tune` (tturt.studies.tuning), kept so that

    python tools/tune_gains.py --out data/gains/tuned.json

still works; it takes every option of `tturt tune` (`tturt tune --help`). The shipped
gains/tuned.json came from the closed-loop method with 700 evaluations, validated with
the rate gate and the predictive policy:

    python tools/tune_gains.py --out data/gains/tuned.json --max-evaluations 700 \\
        --validation-policies predictive
"""
from __future__ import annotations

import sys

from tturt.cli import main

if __name__ == "__main__":
    sys.exit(main(["tune", *sys.argv[1:]]))
