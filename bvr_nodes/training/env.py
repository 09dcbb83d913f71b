"""Gymnasium environment for the PHP-ROW heading/altitude/speed actor (paper section 3.3).

## Description
One JSBSim F-16 must fly a desired heading, altitude and speed. An agent step is 0.2 s
(12 JSBSim frames at 60 Hz). With **PHP** (priority heading polling) the episode is polled every
``poll_steps`` (250) steps: if the desired heading has been reached new random targets are drawn,
otherwise the episode ends. **ROW** (random observation weight) ~ U[0, 1] is drawn once per
episode, weights the roll reward and is observed.

## Action space — ``Box([-1]*4, [1]*4)``, normalised
| Num | Action | Min | Max | maps to |
| --- | --- | --- | --- | --- |
| 0 | aileron | -1 | 1 | roll right positive |
| 1 | elevator | -1 | 1 | nose up positive |
| 2 | rudder | -1 | 1 | yaw right positive |
| 3 | throttle | -1 | 1 | throttle = (a + 1) / 2 ∈ [0, 1] |

The [0, 1] throttle of the paper is reached through :func:`bvr_nodes.core.flight.policy.to_command`,
the same mapping the actor node uses; out-of-range actions are clipped.

## Observation space
The 13 variables of :mod:`bvr_nodes.core.flight.observation` (its docstring has the table).

## Rewards (per step)
``R = R_ψ + R_H + R_V + R_φ`` with ``R_ψ = exp(-(Δψ/(π/36))²)``, ``R_H = exp(-(ΔH/15.24 m)²)``,
``R_V = exp(-(ΔV/20 m/s)²)``, ``R_φ = ROW · exp(-(φ/0.3 rad)²)``; a crash adds ``-1``.

With shaping weights (a deviation, see README) each step also earns the potential-based term
``F = γ Φ(s') − Φ(s)``, ``Φ = −w_ψ |Δψ| / π − w_H |ΔH| / 1000 m``, with the target in force
during the step. The paper's R_ψ and R_H are flat beyond ~15° and ~30 m of error, so without F
a policy that has never turned far (or has lost a kilometre of altitude) sees no gradient back
towards the target; potential-based shaping leaves the optimal policy unchanged (Ng, Harada &
Russell 1999). Φ is evaluated at the terminal state too, never set to 0, so ending an episode
far off target earns no bonus.

Because F leaves the optimum unchanged, it gives no reason to *stay* near the altitude target:
holding 500 m off it earns in F exactly what closing it would, and R_H is zero beyond ~30 m, so
actors trained with F alone settled 350–650 m off the setpoint in level flight and lost 2–5 km
in sustained turns. ``altitude_penalty`` (a deviation, see README) adds the per-step term
``−w_P · min(|ΔH|, 3 km) / 1 km``, which does change the optimum: every metre off costs.
``speed_penalty`` does the same for speed, ``−w_S · min(|ΔV|, 200 m/s) / 100 m/s``: a sustained
turn that bleeds 100 m/s of speed to keep its rate is what lost Experiment 1 its altitude.
``heading_penalty`` adds ``−w_ψP · |Δψ| / π`` per step: the paper's R_ψ is flat beyond ~15°
and F only pays for progress, so neither prices how *long* a turn takes (Fig 11's settle time).

Per-step penalties make termination attractive: an episode that ends stops paying them, and the
crash penalty (−1) is far smaller than a few seconds of them, so an actor that had bled its
speed in a turn learnt to stay slow (and be terminated) rather than recover — it then mushed
down at 65 m/s and full aft stick in Experiment 1. With ``nonnegative_penalties`` each step adds
back the penalties' bound (w_P · 3 + w_S · 2 + w_ψP): the optimum among flights that do not end
is unchanged, and every step flown is worth at least as much as ending.

## Target segments (a deviation, see README)
The paper draws only fixed targets (``step``). A tactics layer does not: it steers at a bearing
that moves as the aircraft flies, often faster than the aircraft can turn (a waypoint inside the
turn circle, an opponent abeam). With ``segment_mix = (p_step, p_waypoint, p_orbit)`` each
target draw picks one of

| segment | heading target, recomputed every step | PHP poll |
| --- | --- | --- |
| ``step`` | fixed (the paper's task) | ``|Δψ| ≤ tolerance`` or terminated |
| ``waypoint`` | bearing to a point 0.5–15 km away (orbits it once reached) | new draw, no check |
| ``orbit`` | own heading ± 60…150°: a sustained maximum-rate turn | new draw after ``orbit_polls`` polls, no check |

An orbit lasts ``orbit_polls`` poll periods (default 1, 250 steps). A heavy jet in thin air bleeds
its energy over ~400 steps of a hard turn (at 9 km, full fuel: 280 → 230 m/s and the altitude
going with it), so a 250-step orbit never shows the actor the end of a bank it cannot sustain.

The altitude and speed targets of every segment are fixed, drawn as for ``step``; holding them
through a sustained turn is what the moving segments teach.

## Termination (``terminated``) and truncation (``truncated``)
| condition | kind |
| --- | --- |
| PHP poll with ``|Δψ| > heading_tolerance_rad`` | terminated (``php_miss``) |
| altitude < 1000 m, > ceiling, ``|Nz|`` > 10 g, body rate > 10 rad/s, Mach > 2.5, non-finite | terminated, crash penalty |
| airspeed < ``min_airspeed_mps`` | terminated, crash penalty |
| ``max_steps`` (1000) reached | truncated |
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from bvr_nodes.core.common.config import LimitsConfig
from bvr_nodes.core.common.frames import bearing_of_enu_vector
from bvr_nodes.core.flight.aircraft import Aircraft, AircraftState, InitialConditions
from bvr_nodes.core.flight.observation import DH_SCALE_M, OBS_DIM, heading_error_rad, observation
from bvr_nodes.core.flight.policy import ACT_DIM, to_command
from bvr_nodes.core.simulation.world import limit_violation

HEADING_SIGMA_RAD = math.pi / 36.0
ALTITUDE_SIGMA_M = 15.24
SPEED_SIGMA_MPS = 20.0
ROLL_SIGMA_RAD = 0.3
CRASH_PENALTY = -1.0
#: Target segment kinds (module docstring), in the order of ``EnvConfig.segment_mix``.
SEGMENTS = ("step", "waypoint", "orbit")
WAYPOINT_RANGE_M = (500.0, 15000.0)
ALTITUDE_PENALTY_CAP_M = 3000.0
SPEED_PENALTY_CAP_MPS = 200.0
ORBIT_OFFSET_RAD = (math.radians(60.0), math.radians(150.0))


@dataclass(frozen=True)
class EnvConfig:
    """Switches and ranges of the training task (the comparison models flip ``php``/``row_mode``).

    | field | unit | meaning |
    | --- | --- | --- |
    | php | - | priority heading polling on/off |
    | row_mode | - | ``random`` (U[0,1] per episode) or ``fixed`` (``row_value``) |
    | row_value | - | the fixed ROW for ``row_mode='fixed'`` |
    | poll_steps | steps | PHP polling period |
    | max_steps | steps | truncation |
    | heading_tolerance_rad | rad | "desired heading reached" at a poll |
    | init_altitude_m, init_speed_mps | m, m/s | start ranges (uniform) |
    | init_fuel_fraction | - | start fuel range, fraction of the internal tanks (uniform; ``None``: JSBSim's load, 3,000 lb of the F-16's 6,972, on which the shipped actor was trained) |
    | target_altitude_m | m | absolute range of altitude targets |
    | target_speed_mps | m/s | absolute range of speed targets |
    | easy_change, hard_change | rad, m, m/s | (heading, altitude, speed) change of a target draw from the current state, at difficulty 0 and 1: a draw is current ± U(0, easy + d (hard − easy)) |
    | difficulty | - | d ∈ [0, 1]; the trainer's curriculum raises it (``set_difficulty``) |
    | min_airspeed_mps | m/s | below this the aircraft has departed controlled flight |
    | heading_shaping | - | w_ψ of the potential-based heading term (0: the paper's reward only) |
    | altitude_shaping | 1/km | w_H of the potential-based altitude term (0: off) |
    | altitude_penalty | 1/km | w_P of the per-step altitude error penalty (0: off) |
    | speed_penalty | 1/(100 m/s) | w_S of the per-step speed error penalty (0: off) |
    | heading_penalty | 1/π | w_ψP of the per-step heading error penalty (0: off) |
    | nonnegative_penalties | - | add the penalties' bound back every step, so no step's penalty is negative (module docstring) |
    | shaping_gamma | - | γ of that term; the trainer sets it to its own discount |
    | dh_scale_m | m | scale of the observed altitude error (:mod:`bvr_nodes.core.flight.observation`) |
    | segment_mix | - | probabilities of the ``step``, ``waypoint``, ``orbit`` segments (module docstring); ``(1, 0, 0)`` is the paper's task |
    | orbit_polls | polls | how many poll periods an ``orbit`` segment lasts |
    """

    php: bool = True
    row_mode: str = "random"
    row_value: float = 1.0
    poll_steps: int = 250
    max_steps: int = 1000
    heading_tolerance_rad: float = math.radians(10.0)
    init_altitude_m: tuple[float, float] = (3000.0, 10000.0)
    init_speed_mps: tuple[float, float] = (200.0, 340.0)
    init_fuel_fraction: tuple[float, float] | None = None
    target_altitude_m: tuple[float, float] = (2000.0, 11000.0)
    target_speed_mps: tuple[float, float] = (180.0, 400.0)
    easy_change: tuple[float, float, float] = (math.radians(30.0), 100.0, 10.0)
    hard_change: tuple[float, float, float] = (math.pi, 2000.0, 120.0)
    difficulty: float = 1.0
    min_airspeed_mps: float = 60.0
    heading_shaping: float = 0.0
    altitude_shaping: float = 0.0
    altitude_penalty: float = 0.0
    speed_penalty: float = 0.0
    heading_penalty: float = 0.0
    nonnegative_penalties: bool = False
    shaping_gamma: float = 0.99
    segment_mix: tuple[float, float, float] = (1.0, 0.0, 0.0)
    orbit_polls: int = 1
    dh_scale_m: float = DH_SCALE_M
    model: str = "f16"
    limits: LimitsConfig = field(default_factory=lambda: LimitsConfig(
        altitude_floor_m=1000.0, altitude_ceiling_m=20000.0, max_load_factor_g=10.0,
        max_mach=2.5, max_rate_radps=10.0))

    def __post_init__(self) -> None:
        if self.row_mode not in ("random", "fixed"):
            raise ValueError(f"row_mode must be 'random' or 'fixed', got {self.row_mode!r}")
        if not 0.0 <= self.row_value <= 1.0:
            raise ValueError(f"row_value must lie in [0, 1], got {self.row_value}")
        for name in ("heading_shaping", "altitude_shaping", "altitude_penalty", "speed_penalty",
                     "heading_penalty"):
            w = getattr(self, name)
            if not (math.isfinite(w) and w >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {w}")
        if not 0.0 < self.shaping_gamma <= 1.0:
            raise ValueError(f"shaping_gamma must lie in (0, 1], got {self.shaping_gamma}")
        lo, hi = self.init_speed_mps
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
            raise ValueError(f"init_speed_mps must be 0 < low <= high, got {self.init_speed_mps}")
        if not (math.isfinite(self.dh_scale_m) and self.dh_scale_m > 0.0):
            raise ValueError(f"dh_scale_m must be finite and > 0, got {self.dh_scale_m}")
        if self.init_fuel_fraction is not None:
            lo, hi = self.init_fuel_fraction
            if not 0.0 <= lo <= hi <= 1.0:
                raise ValueError("init_fuel_fraction must be 0 <= low <= high <= 1, got "
                                 f"{self.init_fuel_fraction}")
        mix = tuple(self.segment_mix)
        if (len(mix) != len(SEGMENTS) or not all(math.isfinite(p) and p >= 0.0 for p in mix)
                or sum(mix) <= 0.0):
            raise ValueError(f"segment_mix must be {len(SEGMENTS)} finite probabilities >= 0 "
                             f"with a positive sum, got {self.segment_mix}")
        if not (isinstance(self.orbit_polls, int) and self.orbit_polls >= 1):
            raise ValueError(f"orbit_polls must be an integer >= 1, got {self.orbit_polls!r}")


#: The four models of the paper's comparison.
VARIANTS: dict[str, EnvConfig] = {
    "php_row": EnvConfig(),
    "ppo": EnvConfig(php=False, row_mode="fixed", row_value=1.0),
    # The ablation's missing cell: no PHP, ROW ~ U[0, 1] as PHP-ROW (isolates PHP).
    "no_php": EnvConfig(php=False),
    "full_roll": EnvConfig(row_mode="fixed", row_value=1.0),
    "no_roll": EnvConfig(row_mode="fixed", row_value=0.0),
}


def shaping_potential(state: AircraftState, heading_rad: float, altitude_m: float,
                      heading_weight: float, altitude_weight_per_km: float) -> float:
    """Φ of the shaping term (module docstring)."""
    return (-heading_weight * abs(heading_error_rad(heading_rad, state.heading_rad)) / math.pi
            - altitude_weight_per_km * abs(altitude_m - state.altitude_m) / 1000.0)


def step_reward(state: AircraftState, heading_rad: float, altitude_m: float, speed_mps: float,
                row: float) -> float:
    """R_ψ + R_H + R_V + R_φ (module docstring)."""
    dpsi = heading_error_rad(heading_rad, state.heading_rad)
    return (math.exp(-(dpsi / HEADING_SIGMA_RAD) ** 2)
            + math.exp(-((altitude_m - state.altitude_m) / ALTITUDE_SIGMA_M) ** 2)
            + math.exp(-((speed_mps - state.airspeed_mps) / SPEED_SIGMA_MPS) ** 2)
            + row * math.exp(-(state.roll_rad / ROLL_SIGMA_RAD) ** 2))


class HeadingEnv(gym.Env):
    """See module docstring."""

    metadata: typing.ClassVar[dict] = {"render_modes": []}

    def __init__(self, config: EnvConfig | None = None) -> None:
        self.config = config or EnvConfig()
        self.aircraft = Aircraft(self.config.model)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)
        self.state: AircraftState | None = None
        self.target = (0.0, 0.0, 0.0)
        self.segment = "step"
        self._segment_param = (0.0, 0.0)  # waypoint (east, north) m, or orbit offset (rad, 0)
        self._polls_left = 0  # further polls the current orbit segment lasts
        self.row = 0.0
        self.steps = 0
        self.difficulty = self.config.difficulty
        c = self.config
        self._penalty_bound = (c.altitude_penalty * ALTITUDE_PENALTY_CAP_M / 1000.0
                               + c.speed_penalty * SPEED_PENALTY_CAP_MPS / 100.0
                               + c.heading_penalty)

    def set_difficulty(self, difficulty: float) -> None:
        """Curriculum hook (called through the vector env): 0 = small target changes, 1 = full."""
        self.difficulty = float(min(max(difficulty, 0.0), 1.0))

    def change_range(self) -> tuple[float, float, float]:
        """Current (heading rad, altitude m, speed m/s) half-ranges of a target draw."""
        d = self.difficulty
        return tuple(e + d * (h - e) for e, h in zip(self.config.easy_change, self.config.hard_change))

    # -- task -------------------------------------------------------------------------------
    def _draw_target(self, altitude_m: float) -> tuple[float, float, float]:
        c, rng = self.config, self.np_random
        dpsi, dh, dv = self.change_range()
        heading = float((self.state.heading_rad + rng.uniform(-dpsi, dpsi)) % (2.0 * math.pi))
        alt = float(np.clip(altitude_m + rng.uniform(-dh, dh), *c.target_altitude_m))
        speed = float(np.clip(self.state.airspeed_mps + rng.uniform(-dv, dv), *c.target_speed_mps))
        mix = np.asarray(c.segment_mix, dtype=float)
        self.segment = "step" if mix[1:].sum() == 0.0 else str(
            SEGMENTS[int(rng.choice(len(SEGMENTS), p=mix / mix.sum()))])
        if self.segment == "waypoint":
            bearing = self.state.heading_rad + rng.uniform(-math.pi, math.pi)
            dist = rng.uniform(*WAYPOINT_RANGE_M)
            self._segment_param = (self.state.east_m + dist * math.sin(bearing),
                                   self.state.north_m + dist * math.cos(bearing))
        elif self.segment == "orbit":
            self._segment_param = (float(rng.choice((-1.0, 1.0)) * rng.uniform(*ORBIT_OFFSET_RAD)),
                                   0.0)
            self._polls_left = c.orbit_polls - 1
        return self._moving_heading((heading, alt, speed))

    def _moving_heading(self, target: tuple[float, float, float]) -> tuple[float, float, float]:
        """The target with its heading recomputed from the current state (moving segments)."""
        s = self.state
        if self.segment == "waypoint":
            heading = bearing_of_enu_vector(self._segment_param[0] - s.east_m,
                                            self._segment_param[1] - s.north_m)
        elif self.segment == "orbit":
            heading = (s.heading_rad + self._segment_param[0]) % (2.0 * math.pi)
        else:
            return target
        return (heading, target[1], target[2])

    def set_target(self, heading_rad: float, altitude_m: float, speed_mps: float) -> None:
        """Override the current target with a fixed one (evaluation and experiments)."""
        self.segment = "step"
        self.target = (heading_rad % (2.0 * math.pi), altitude_m, speed_mps)

    def _obs(self) -> np.ndarray:
        return observation(self.state, *self.target, self.row, self.config.dh_scale_m)

    # -- gym API ----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        c, rng = self.config, self.np_random
        options = options or {}
        ic = options.get("initial_conditions") or InitialConditions(
            lat_deg=30.0, lon_deg=120.0, altitude_m=float(rng.uniform(*c.init_altitude_m)),
            heading_rad=float(rng.uniform(0.0, 2.0 * math.pi)),
            speed_mps=float(rng.uniform(*c.init_speed_mps)),
            fuel_fraction=(None if c.init_fuel_fraction is None
                           else float(rng.uniform(*c.init_fuel_fraction))))
        self.state = self.aircraft.reset(ic)
        self.row = float(rng.uniform(0.0, 1.0)) if c.row_mode == "random" else c.row_value
        if "row" in options:
            self.row = float(options["row"])
        self.segment = "step"
        self.target = options.get("target") or self._draw_target(self.state.altitude_m)
        self.steps = 0
        return self._obs(), {"row": self.row, "target": self.target}

    def step(self, action):
        c = self.config
        weights = (c.heading_shaping, c.altitude_shaping)
        shaped = weights != (0.0, 0.0)
        phi = shaping_potential(self.state, *self.target[:2], *weights) if shaped else 0.0
        self.state = self.aircraft.step(to_command(action))
        self.steps += 1
        self.target = self._moving_heading(self.target)
        reward = step_reward(self.state, *self.target, self.row)
        if c.altitude_penalty:
            reward -= c.altitude_penalty * min(abs(self.target[1] - self.state.altitude_m),
                                               ALTITUDE_PENALTY_CAP_M) / 1000.0
        if c.speed_penalty:
            reward -= c.speed_penalty * min(abs(self.target[2] - self.state.airspeed_mps),
                                            SPEED_PENALTY_CAP_MPS) / 100.0
        if c.heading_penalty:
            reward -= c.heading_penalty * abs(
                heading_error_rad(self.target[0], self.state.heading_rad)) / math.pi
        if c.nonnegative_penalties:
            reward += self._penalty_bound
        if shaped:
            reward += c.shaping_gamma * shaping_potential(self.state, *self.target[:2],
                                                          *weights) - phi
        info: dict = {}
        terminated = False
        reason = limit_violation(self.state, c.limits)
        if reason is None and self.state.airspeed_mps < c.min_airspeed_mps:
            reason = f"airspeed {self.state.airspeed_mps:.0f} m/s below {c.min_airspeed_mps:.0f} m/s"
        if reason is not None:
            reward += CRASH_PENALTY
            terminated = True
            info["crash"] = reason
        elif (c.php and self.steps % c.poll_steps == 0 and self.segment == "orbit"
              and self._polls_left > 0):
            self._polls_left -= 1  # the orbit goes on (orbit_polls)
        elif c.php and self.steps % c.poll_steps == 0 and self.segment != "step":
            self.target = self._draw_target(self.state.altitude_m)  # moving: no "reached" test
        elif c.php and self.steps % c.poll_steps == 0:
            dpsi = heading_error_rad(self.target[0], self.state.heading_rad)
            if abs(dpsi) <= c.heading_tolerance_rad:
                info["php_hit"] = True
                self.target = self._draw_target(self.state.altitude_m)
            else:
                terminated = True
                info["php_miss"] = True
        truncated = not terminated and self.steps >= c.max_steps
        if not math.isfinite(reward):
            reward = CRASH_PENALTY  # Never hand a NaN to the learner; the crash check ended it.
        return self._obs(), float(reward), terminated, truncated, info
