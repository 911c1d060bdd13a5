"""The 3D view of a run (`tturt view`, the `viewer` extra: rerun-sdk): `recording` turns a
SimulationResult (a simulate run, a scenario rerun, an LCM log read back) into a rerun
recording, the vehicle in 3D on one timeline with its time series."""
