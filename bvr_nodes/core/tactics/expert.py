"""Expert BVR rule policy: Situation → one of the six maneuvers.

It labels the expert dataset the Bayesian network learns from, and it flies the opponent. The
rules read the situation through the *fuzzy hard states* (:mod:`bvr_nodes.core.sensing.fuzzy`), i.e.
their thresholds are the membership crossover points: 40 km of range, 1000 m of height. So the
policy is a function of the network's parent variables and the head-to-head network can
represent it exactly — what the network cannot see (missiles left, time) the rules do not use.

First matching rule wins:

| # | condition | maneuver |
| --- | --- | --- |
| 1 | W = Y | tail_escape |
| 2 | F = N | directional_attack |
| 3 | G = Y | offset_guidance |
| 4 | L = Y | weapon_launch |
| 5 | S = Y and (S_D = L or S_H = P) | climbing_expansion |
| 6 | S = Y | s_maneuver (about T_az) |
| 7 | C = N (no track, no live contact yet: the start, or after a kill) | directional_attack |
| 8 | otherwise (no track, contact lost) | s_maneuver (about T_last, else P_az) |

Why, rule by rule:

1. An opponent seeker is on us: turn cold and outrun it before anything else.
2. Outside the operational area: head back for the penetration point.
3. Own missile needs midcourse support: crank 30° to keep target and missile in the radar.
4. Track inside the launch envelope with a missile left: hold and fire.
5. Far track, or a target ≥ 1000 m above: close while climbing, which extends the
   missile's envelope ("climb and close on a track").
6. Near track, same height or below, but no shot (out of missiles, or a poor aspect):
   weave about T_az, closing while denying the opponent a stable shot.
7. No opponent met yet, or the one met is down: break through toward the penetration point
   at cruise speed (the paper's Fig 15: "directional breakthrough" at the start and again
   after the kill).
8. A track was held and lost: search; the S pattern about the last track bearing (then P_az)
   sweeps a wider radar sector while it advances.

The threat parents, T (a shot at us believed in the air, :mod:`~bvr_nodes.core.sensing.threat`)
and K (a launch known: indicated by the RWR, or a heard seeker), are read by the hand rules only
through a *threat variant* (:data:`THREAT_VARIANTS`); the plain expert (``ignore``, the default
and the ``expert`` seat) flies the table above. A variant named ``launch_<v>`` adds the rule of
``<v>`` on K instead of T: it defends from an indicated launch on, and never on the belief's
assumed shots (``results/threats``: reading those cost every variant on the league).

| variant | rule added (W = N, T = Y) | why |
| --- | --- | --- |
| ``ignore`` | none | the hand rules as fitted by the paper's network |
| ``defend`` | before rule 3: tail_escape (drag from the shooter's RWR bearing) | the fly-outs (``results/missile_defence``): a drag begun at launch defeats every shot from 25 km and beyond; begun at the warning only 1 in 3 at 25 km |
| ``support_then_defend`` | after rule 3 (own missile supported first): tail_escape | a shot of ours already in the air is worth finishing; defend as soon as it needs no support |
| ``shoot_support_defend`` | after rule 4 (own shot and its support first): tail_escape | shoot first, support the shot, then defend: the belief turns on about where the opponent's R_max begins, before own fire zone, so the variants above never fire at an opponent that holds us in its radar |
| ``defend_before_breakthrough`` | before rule 7 (C = N: no contact yet, or the opponent just shot down): tail_escape | a trade: in the AI's league rounds most of its losses come after its own kill, from the dead shooter's missile still in the air while the AI breaks through toward it (``results/threats``) |

S_A and S_V are left out on purpose: these are the hand rules of a pilot who does not weigh
aspect (S_A, the angle advantage) or a speed difference, the baseline the learned teachers
(``experiments/teachers/``) have to beat. They stay in the
network as evidence (the paper's topology), where the fit learns that they do not matter.
An unknown S_D with a track counts as far (rule 5): a missing range must not look like a shot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics.maneuvers import Maneuver

#: Rule table as (rule number, maneuver, reason), for logging and the dataset's provenance.
RULES: tuple[tuple[int, Maneuver, str], ...] = (
    (1, Maneuver.TAIL_ESCAPE, "missile warning"),
    (2, Maneuver.DIRECTIONAL_ATTACK, "outside the operational area"),
    (3, Maneuver.OFFSET_GUIDANCE, "own missile needs datalink support"),
    (4, Maneuver.WEAPON_LAUNCH, "inside the launch envelope"),
    (5, Maneuver.CLIMBING_EXPANSION, "far track or target above: climb and close"),
    (6, Maneuver.S_MANEUVER, "near track, no shot: weave toward the target"),
    (7, Maneuver.DIRECTIONAL_ATTACK, "no contact yet, or the opponent down: break through"),
    (8, Maneuver.S_MANEUVER, "contact lost: search"),
)


#: The rules added on the threat parent (module table), without the parent's prefix.
_THREAT_RULES: tuple[str, ...] = ("defend", "support_then_defend", "shoot_support_defend",
                                  "defend_before_breakthrough")
#: How the hand rules read a threat parent (module table): on T, or on K (``launch_``).
THREAT_VARIANTS: tuple[str, ...] = ("ignore", *_THREAT_RULES,
                                     *(f"launch_{v}" for v in _THREAT_RULES))
def threat_parent(threat: str) -> str | None:
    """The parent a threat variant reads: ``K`` for the ``launch_`` ones, ``T`` for the
    others, ``None`` for ``ignore``."""
    if threat == "ignore":
        return None
    return "K" if threat.startswith("launch_") else "T"


#: The rule number of the threat rule (it follows the eight of :data:`RULES`).
THREAT_RULE = 9


def rule_from_states(states: Mapping[str, str | None], threat: str = "ignore") -> int:
    """Number of the first rule (module table) that matches the hard ``states``; with a
    threat variant other than ``ignore``, :data:`THREAT_RULE` where it applies."""
    parent = threat_parent(threat)
    believed = parent is not None and states.get(parent) == fuzzy.YES
    threat = threat.removeprefix("launch_")
    if states.get("W") == fuzzy.YES:
        return 1
    if states.get("F") == fuzzy.NO:
        return 2
    if believed and threat == "defend":
        return THREAT_RULE
    if states.get("G") == fuzzy.YES:
        return 3
    if believed and threat == "support_then_defend":
        return THREAT_RULE
    if states.get("L") == fuzzy.YES:
        return 4
    if believed and threat in ("defend", "support_then_defend", "shoot_support_defend"):
        return THREAT_RULE
    if states.get("S") == fuzzy.YES:
        if states.get("S_D") != "S" or states.get("S_H") == "P":
            return 5
        return 6
    if states.get("C") == fuzzy.NO:
        return THREAT_RULE if believed else 7
    return 8


def maneuver_of_rule(rule: int) -> Maneuver:
    """The maneuver of rule number ``rule`` (:data:`RULES`, or the threat rule)."""
    return Maneuver.TAIL_ESCAPE if rule == THREAT_RULE else RULES[rule - 1][1]


def maneuver_from_states(states: Mapping[str, str | None], threat: str = "ignore") -> Maneuver:
    """The expert's maneuver for hard ``states`` (network variable → state, ``None`` unknown)."""
    return maneuver_of_rule(rule_from_states(states, threat))


def choose(situation: Situation, threat: str = "ignore") -> Maneuver:
    """The expert's maneuver for ``situation`` (``threat``: :data:`THREAT_VARIANTS`)."""
    return maneuver_from_states(fuzzy.hard_states(situation), threat)


def synthetic_situation(rng: np.random.Generator) -> Situation:
    """A random situation covering every rule, for tests and benchmarks (not the real dataset).

    Scores are drawn uniformly over their useful span (each covers every fuzzy set); a third of
    the draws have no radar track (scores NaN, no launch cue, as the sensors would report), and
    half of those no contact either (unless a missile is under support).
    """
    track = bool(rng.random() < 2.0 / 3.0)
    guiding = bool(rng.random() < (0.2 if track else 0.05))
    nan = math.nan
    s_a = float(rng.uniform(-1.0, 1.0)) if track else nan
    s_h = float(rng.uniform(-0.35, 0.35)) if track else nan
    s_v = float(rng.uniform(-0.35, 0.35)) if track else nan
    s_d = float(rng.uniform(0.05, 1.0)) if track else nan
    return Situation(
        delta_d_m=s_d * 100_000.0, delta_h_m=s_h * 10_000.0, s_d=s_d, s_h=s_h, s_v=s_v, s_a=s_a,
        w_missile_warning=bool(rng.random() < 0.2),
        s_radar_track=track,
        g_datalink_guidance=guiding,
        f_inside_area=bool(rng.random() < 0.9),
        l_launch_cue=bool(track and rng.random() < 0.25),
        # A missile under support was fired at a track: contact (the sensors' memory).
        c_contact=bool(track or guiding or rng.random() < 0.5),
        delta_phi_rad=s_a * math.pi,
    )
