"""How fast can the JSBSim F-16 turn 90° at all? The floor under Fig 11's settle criterion.

The f16 model's fly-by-wire pitch channel feeds back ``6.2 · q`` (pitch rate) against the stick
(``fcs/pitch-rate-norm`` in ``aircraft/f16/f16.xml``), so full aft stick commands a pitch rate,
not a load factor. This flies open-loop bang-bang turns (full aileron to a bank, full aft stick,
full afterburner, roll out a lead angle before the heading) from Fig 11's start (20,000 ft,
300 m/s), searches the bank and the lead, and prints the fewest steps after which
|Δψ(t)|/|Δψ(0)| ≤ 0.1 holds (the criterion of ``training.evaluate``), with the sustained turn
rate at full aft stick. Altitude is ignored, so the floor is optimistic for level turns.

It also prints what that rate means for Experiment 1's waypoint 1 (2 km abeam of the start):
a sustained level turn of radius r = V/ω centred r abeam passes it at r − (2 km − r) at the
closest (the first seconds of a turn are faster than the sustained rate, so a little closer).

    .venv/bin/python experiments/turn_floor.py [--speed 300] [--turn 90]
"""

from __future__ import annotations

import argparse
import itertools
import math

import numpy as np

from bvr_nodes.core.common import frames
from bvr_nodes.core.flight.aircraft import AGENT_DT_S, Aircraft, Command, InitialConditions
from bvr_nodes.core.flight.observation import heading_error_rad
from bvr_nodes.training.evaluate import settle_step

ALTITUDE_M = 20000 * frames.FT_TO_M
WINDOW_STEPS = 250


def bang_bang(ac: Aircraft, speed_mps: float, turn_deg: float, bank_deg: float,
              lead_deg: float) -> int:
    """Settle step of one open-loop turn (roll in, full pull, roll out at ``lead_deg``)."""
    s = ac.reset(InitialConditions(30.0, 120.0, ALTITUDE_M, 1.0, speed_mps))
    target = (1.0 + math.radians(turn_deg)) % (2 * math.pi)
    errs, rolling_out = [], False
    for _ in range(WINDOW_STEPS):
        e = heading_error_rad(target, s.heading_rad)
        rolling_out |= abs(e) < math.radians(lead_deg)
        if rolling_out:  # wings level, hold the heading
            cmd = Command(float(np.clip(-3.0 * s.roll_rad - 0.5 * s.p_radps + 2.0 * e, -1, 1)),
                          0.0, 0.0, 1.0)
        else:
            bank = math.radians(bank_deg) * math.copysign(1.0, e)
            cmd = Command(float(np.clip(3.0 * (bank - s.roll_rad), -1, 1)),
                          1.0 if abs(s.roll_rad) > 0.6 * abs(bank) else 0.2, 0.0, 1.0)
        s = ac.step(cmd)
        errs.append(abs(heading_error_rad(target, s.heading_rad)))
    return settle_step(np.array(errs) / math.radians(turn_deg))


def sustained_rate_degps(ac: Aircraft, speed_mps: float, bank_deg: float = 80.0) -> float:
    """Mean turn rate over 10–20 s of a full-aft-stick turn at ``bank_deg``."""
    s = ac.reset(InitialConditions(30.0, 120.0, ALTITUDE_M, 1.0, speed_mps))
    psi = []
    for _ in range(int(20.0 / AGENT_DT_S)):
        s = ac.step(Command(float(np.clip(3.0 * (math.radians(bank_deg) - s.roll_rad), -1, 1)),
                            1.0, 0.0, 1.0))
        psi.append(s.heading_rad)
    half = len(psi) // 2
    return math.degrees(np.unwrap(psi)[-1] - np.unwrap(psi)[half]) / ((len(psi) - half) * AGENT_DT_S)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speed", type=float, default=300.0, help="start speed, m/s")
    p.add_argument("--turn", type=float, default=90.0, help="heading change, deg")
    a = p.parse_args()
    ac = Aircraft()
    trials = sorted((bang_bang(ac, a.speed, a.turn, bank, lead), bank, lead)
                    for bank, lead in itertools.product((60, 70, 80, 85, 90, 100),
                                                        (0, 2, 5, 8, 10, 15, 20)))
    settle, bank, lead = trials[0]
    rate = sustained_rate_degps(ac, a.speed)
    radius_m = a.speed / math.radians(rate)
    print(f"{a.turn:g}° at {a.speed:g} m/s: fewest settle steps {settle} (bank {bank}°, "
          f"roll-out lead {lead}°); sustained turn rate at full aft stick {rate:.1f}°/s, "
          f"radius {radius_m / 1000:.2f} km; Experiment 1's waypoint 1 passed at "
          f"about {(2 * radius_m - 2000.0) / 1000:.2f} km in a sustained level turn at this speed")


if __name__ == "__main__":
    main()
