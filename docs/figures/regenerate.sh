#!/bin/sh
# Regenerates the figures of README.md that `tturt sweep` draws (tturt.studies.plots), from the
# installed package: sh docs/figures/regenerate.sh (about 10 s). The map figures
# (map_*.png) come from `tturt map` and lcm_spy.png is a screenshot: not redrawn here.
set -eu
cd "$(dirname "$0")"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
paper="--controllers pd pdsmc --durations 0.3 0.6 0.9 1.2 1.5"

# "The paper's simulation scenario": PD and PD-SMC with the paper's rule and durations.
tturt sweep $paper --quiet --out "$work/paper" > /dev/null
cp "$work/paper/fig5_phase_pd.png" sweep_fig5_pd.png
cp "$work/paper/fig5_phase_pdsmc.png" sweep_fig5_pdsmc.png
cp "$work/paper/timeseries_900ms.png" sweep_timeseries_900ms.png
# The default sweep (every variant, 0.3 to 3.5 s): the error norm per policy.
tturt sweep --quiet --out "$work/default" > /dev/null
cp "$work/default/fig9_error_norm.png" sweep_fig9.png
# The paper's simplification, and the experiment scenario.
tturt sweep $paper --restrict-xy-in-vertical --quiet --out "$work/simplified" > /dev/null
cp "$work/simplified/fig9_error_norm.png" simplified_fig9.png
tturt sweep $paper --scenario experiment --quiet --out "$work/experiment" > /dev/null
cp "$work/experiment/fig9_error_norm.png" experiment_fig9.png
echo "wrote sweep_fig5_pd.png sweep_fig5_pdsmc.png sweep_timeseries_900ms.png sweep_fig9.png simplified_fig9.png experiment_fig9.png"
