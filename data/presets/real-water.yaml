# Controller preset for real water on thrusters that are off while they tilt (the paper's
# hardware): `preset: real-water` (tturt simulate --preset real-water, simulate(preset=...)).
# A preset sets the law, its terms, the policy, tilt control and the gains; the tilt
# duration, thrust limit and tilt gate stay the hardware's. docs/real-water.md has what it
# achieves and where it falls short.
law: pdsmc
switching_function: sigmoid
policy:
  # the rollouts carry the observer's disturbance estimate: they know the current
  name: predictive
  # leave horizontal when roll or pitch, projected over one tilt, runs away past 20 deg
  # (docs/real-water.md: no run diverges, still water keeps its random starts)
  danger: 2
tilt_control: false
law_terms:
  # rad/s: slow enough that 0.5 deg/s of rate noise stays below 0.1 N m in the estimate
  observer_bandwidth: 1
