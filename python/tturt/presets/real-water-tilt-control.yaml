# Controller preset for real water on thrusters that may thrust while they rotate:
# `preset: real-water-tilt-control`. The law acts on all six DOFs through B(alpha)^+ during
# a tilt, so the paper's rule switches freely; the observer holds the current and the
# restoring moments. docs/real-water.md has what it achieves.
law: pdsmc
switching_function: sigmoid
policy:
  # the paper's rule never holds the half with the larger error: no danger override needed
  name: paper
tilt_control: true
law_terms:
  observer_bandwidth: 1
