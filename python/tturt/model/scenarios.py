"""The paper's two scenarios (docs/model.md) and what the paper claims about them."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

DEG = np.pi / 180.0

#: The paper's tilting durations, s.
PAPER_TILT_DURATIONS = (0.3, 0.6, 0.9, 1.2, 1.5)


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    eta0: tuple  #: m, rad
    eta_d: tuple  #: m, rad
    options: dict = field(default_factory=dict)  #: extra tturt.simulate keywords

    def claim(self, controller: str, tilt_duration: float) -> str:
        """The paper's statement about this case, for the side-by-side table."""
        if self.name == "simulation":
            if tilt_duration > PAPER_TILT_DURATIONS[-1] + 1e-9:
                return "not studied (> 1500 ms)"
            if controller == "pd":
                return "converges" if tilt_duration < 0.9 - 1e-9 else "fails (>= 900 ms)"
            return "converges (up to 1500 ms)"
        return "PD-SMC error norm 25% below PD (Fig 9)"


#: The paper's cases. Their thrusters are ideal, as the paper's are (its tables are
#: measured so): a vehicle file's `thrusters` rating applies only where asked
#: (water="realistic" or "real-thrusters", --max-thrust, the daemons).
SCENARIOS = {
    "simulation": Scenario(
        name="simulation",
        description="Paper's simulation: from [0.3, -0.3, 0 m, 30, -30, 30 deg] to [0, 0, 0.3 m, 0, 0, 0]; "
        "every dimensionless error starts at 3; ideal thrusters (no limit, no lag: the paper's), still water",
        eta0=(0.3, -0.3, 0.0, 30 * DEG, -30 * DEG, 30 * DEG),
        eta_d=(0.0, 0.0, 0.3, 0.0, 0.0, 0.0),
    ),
    "experiment": Scenario(
        name="experiment",
        description="Paper's experiment as a simulation: from rest at 0 to [0.3, 0, 0.7 m, 0, -30 deg, 0] "
        "with a 1 cm CG offset below the CB acting as a restoring disturbance; ideal thrusters (the paper's)",
        eta0=(0.0,) * 6,
        eta_d=(0.3, 0.0, 0.7, 0.0, -30 * DEG, 0.0),
        options={"cg_offset": (0.0, 0.0, 0.01)},
    ),
}


def paper_expects_convergence(scenario: str, controller: str, tilt_duration: float) -> bool | None:
    """True/False where the paper states convergence or failure, None where it says nothing."""
    if scenario != "simulation" or tilt_duration > PAPER_TILT_DURATIONS[-1] + 1e-9:
        return None
    if controller == "pd":
        return tilt_duration < 0.9 - 1e-9
    return True
