"""Real water: a documented, seeded distribution of the conditions a vehicle meets.

`tturt.simulate(..., water="realistic", seed=S)` draws one set of conditions from the
seed S (the same seed as the sensor noise: one seed, one run) and applies them to every
plant argument not given explicitly. The studies draw whole cases (start, set point and
conditions) with `cases`.

``realistic`` (docs/real-water.md):

- the vehicle's own thrusters (its file's `thrusters`: TTURT's are 60 N with a first-order
  lag of 0.15 s and no deadband);
- a constant horizontal current of 0.1-0.3 m/s in a uniformly random direction;
- a bottom-heavy hull: the CG 0.5-2 cm below the CB and up to 1 mm to each side (the
  controller's model has the CG, as a trimmed vehicle's would);
- sensor noise of 0.005 m and 0.5 deg on the pose, 0.01 m/s and 0.5 deg/s on the rates;
- model error: per-DOF factors uniform in [0.8, 1.2] on the plant's M and D.

``realistic-varying`` is ``realistic`` with the current's speed and heading varying as
first-order Gauss-Markov processes (uuv_simulator's current model): 0.05 m/s about the
mean speed with a 30 s correlation time, 15 deg about the mean heading over 60 s.

``real-thrusters`` is still water with the vehicle's thrusters alone.

``still`` is the paper's water: ideal thrusters, no current, CG at the CB, no noise.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .._ext import _core

DEG = math.pi / 180.0


@dataclass(frozen=True)
class Water:
    """The ranges conditions are drawn from (uniform unless said)."""

    name: str
    description: str
    real_thrusters: bool = False          #: the vehicle's thrusters (its rating), not ideal ones
    current_speed: tuple = (0.0, 0.0)     #: m/s, horizontal, random direction
    cg_below: tuple = (0.0, 0.0)          #: m, CG below the CB
    cg_side: float = 0.0                  #: m, |CG offset| along x and along y at most
    eta_noise: tuple = (0.0, 0.0)         #: m, rad (standard deviations)
    nu_noise: tuple = (0.0, 0.0)          #: m/s, rad/s
    model_error: float = 0.0              #: factors on M and D in [1 - e, 1 + e]
    #: the current's Gauss-Markov variation (speed_std m/s, direction_std rad, time constants s); None: constant
    current_variation: dict | None = None

    def conditions(self, seed: int, thrusters=None) -> dict:
        """tturt.simulate's plant arguments of one draw, from `seed`; `thrusters`: the
        vehicle's ThrusterRating (TTURT's if None), taken when the water has real thrusters."""
        rng = np.random.default_rng([int(seed), 0x57A7E5])  # apart from the noise's own stream
        speed = rng.uniform(*self.current_speed)
        heading = rng.uniform(0.0, 2.0 * math.pi)
        side = rng.uniform(-self.cg_side, self.cg_side, 2)
        below = rng.uniform(*self.cg_below)
        e = self.model_error
        mass, damping = rng.uniform(1.0 - e, 1.0 + e, 6), rng.uniform(1.0 - e, 1.0 + e, 6)
        out = {}
        if self.real_thrusters:
            rating = _core.VehicleParams().thrusters if thrusters is None else thrusters
            out = {"max_thrust": rating.max_thrust, "thrust_time_constant": rating.time_constant,
                   "thrust_deadband": rating.deadband}
        return {
            **out,
            "current": [speed * math.cos(heading), speed * math.sin(heading), 0.0],
            "cg_offset": [float(side[0]), float(side[1]), below],
            "eta_noise_std": [self.eta_noise[0]] * 3 + [self.eta_noise[1]] * 3,
            "nu_noise_std": [self.nu_noise[0]] * 3 + [self.nu_noise[1]] * 3,
            "model_error": {"mass": [float(v) for v in mass], "damping": [float(v) for v in damping]},
            **({"current_variation": dict(self.current_variation)} if self.current_variation else {}),
        }


WATERS = {
    "still": Water("still", "the paper's: ideal thrusters, no current, CG at the CB, no noise, no model error"),
    "realistic": Water(
        "realistic",
        "the vehicle's thrusters (TTURT's: 60 N, 0.15 s lag), a 0.1-0.3 m/s current, the CG 0.5-2 cm below the CB (+-1 mm aside), "
        "sensor noise, +-20 % model error",
        real_thrusters=True, current_speed=(0.1, 0.3), cg_below=(0.005, 0.02),
        cg_side=0.001, eta_noise=(0.005, 0.5 * DEG), nu_noise=(0.01, 0.5 * DEG), model_error=0.2),
}
WATERS["real-thrusters"] = Water(
    "real-thrusters", "still water, but the vehicle's thrusters (TTURT's: 60 N, 0.15 s lag; the gains' test "
    "without a current)", real_thrusters=True)
WATERS["realistic-varying"] = dataclasses.replace(
    WATERS["realistic"], name="realistic-varying",
    description=WATERS["realistic"].description + ", the current's speed and heading varying (Gauss-Markov: "
    "0.05 m/s over 30 s, 15 deg over 60 s)",
    current_variation={"speed_std": 0.05, "speed_time_constant": 30.0, "direction_std": 15 * DEG,
                       "direction_time_constant": 60.0})

#: The kinds of set point the studies draw: level (roll and pitch 0, station keeping) or
#: pitched (pitch +-20 deg).
SETPOINTS = ("level", "pitched")


def water_of(name: str) -> Water:
    """The water of a name; ValueError listing the names."""
    if not isinstance(name, str) or name not in WATERS:
        raise ValueError(f"water: unknown water {name!r}; choose one of {', '.join(WATERS)}")
    return WATERS[name]


def cases(count: int, seed: int, setpoints: str = "level") -> list[dict]:
    """`count` random cases as simulate() arguments: a start at rest (positions +-0.5 m,
    angles +-30 deg) to a set point (positions +-0.5 m, yaw +-45 deg, roll 0, pitch 0 or
    +-20 deg), each with its own seed (for water= and the noise)."""
    if setpoints not in SETPOINTS:
        raise ValueError(f"setpoints: unknown kind {setpoints!r}; choose one of {', '.join(SETPOINTS)}")
    rng = np.random.default_rng(int(seed))
    out = []
    for _ in range(int(count)):
        eta0 = np.r_[rng.uniform(-0.5, 0.5, 3), rng.uniform(-30 * DEG, 30 * DEG, 3)]
        pitch = float(rng.choice([-1.0, 1.0])) * 20 * DEG if setpoints == "pitched" else 0.0
        position, yaw = rng.uniform(-0.5, 0.5, 3), rng.uniform(-45 * DEG, 45 * DEG)
        eta_d = [*position, 0.0, pitch, yaw]
        out.append({"eta0": [float(v) for v in eta0], "eta_d": [float(v) for v in eta_d],
                    "seed": int(rng.integers(0, 2**31 - 1))})
    return out
