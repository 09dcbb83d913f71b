"""The tactic layer (paper section 2.3), ROS-free: situation → posterior → maneuver → setpoint.

One :meth:`Tactician.decide` per situation (every 0.2 s agent step):

| order | what | where |
| --- | --- | --- |
| 1 | posterior P(maneuver given situation): the Bayesian network (hard or soft evidence) or the expert rules as a one-hot posterior | :class:`~bvr_nodes.core.tactics.tactic_tables.TacticTables`, :func:`~bvr_nodes.core.tactics.expert.choose` |
| 2 | keep the flown maneuver or switch | :class:`DecisionGate` |
| 3 | setpoint of the flown maneuver in *this* situation (headings move with it) | :func:`~bvr_nodes.core.tactics.maneuvers.setpoint` |

Policies:

| policy | posterior | needs |
| --- | --- | --- |
| ``bayes`` | the network's, full / partial (NaN inputs left out) or, with ``soft_evidence``, the four scores as membership degrees (virtual evidence) | the fitted network's runtime tables (:class:`~bvr_nodes.core.tactics.tactic_tables.TacticTables`, numpy only) or a :class:`~bvr_nodes.core.tactics.bayes.TacticSelector` (same posterior) |
| ``expert`` | 1 on the expert's maneuver, 0 elsewhere | nothing |
| ``aggressive``, ``disciplined``, ``defensive``, a family member (``league-0`` … ``test-5``: :mod:`~bvr_nodes.core.tactics.doctrine_family`) | 1 on the doctrine's maneuver (:mod:`~bvr_nodes.core.tactics.doctrines`); the doctrine also flies it (its own maneuver parameters, shot rule, keep-in) | a :class:`~bvr_nodes.core.tactics.doctrines.DoctrineConfig` (the operational area) |

Out of missiles (``disengage_when_empty``, ``bayes`` and ``expert``; the doctrines always do):
an aircraft with no missile left and none under support
(:func:`~bvr_nodes.core.tactics.doctrines.out_of_missiles`) flies the tail escape away from the
track, kept inside the area (:func:`~bvr_nodes.core.tactics.doctrines.disengage_setpoint`),
instead of weaving toward an armed opponent; its posterior is then one-hot on
``tail_escape`` (the override, not the network's). Off by default for the expert and for a
network fitted to it (they cannot see missiles left, as the paper's AI), on for a network
whose metadata says it was learnt with it (``disengage_when_empty``: the outcome teacher's);
a situation built without ``missiles_left`` counts as empty.

Decision rule (:class:`DecisionGate`): the first situation decides the argmax. After that, at a
*decision* — the first situation stamped at least ``decision_period_s`` after the last
decision — the argmax replaces the flown maneuver only if its posterior exceeds the flown
one's by more than ``hysteresis``. Between decisions the flown maneuver is kept, except that
Tail Escape (safety-critical: a missile is on us) pre-empts at once whenever it is the argmax.
A situation stamped earlier than the last decision (a new engagement) starts afresh. Ties in
the argmax go to the first maneuver in Table 1 order. Stamps are integer nanoseconds of sim
time, as on the topics (step ``k`` is ``k × 200 000 000`` ns).

This is what ``tactics_node`` runs per ``<ac>/situation`` message and what the in-process
runner (:mod:`bvr_nodes.core.simulation.runner`) runs per step, so both decide identically. Neither
imports pgmpy: :meth:`Tactician.from_network` loads the runtime tables beside the network.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics import doctrines, expert, seats
from bvr_nodes.core.tactics.maneuvers import (
    MANEUVER_NAMES,
    MANEUVERS,
    Maneuver,
    ManeuverConfig,
    Setpoint,
    TrackMemory,
    setpoint,
)
from bvr_nodes.core.tactics.tactic_tables import TacticTables

#: The policies a :class:`Tactician` flies: the registry's seats that are no graph-only seat
#: (:mod:`bvr_nodes.core.tactics.seats`).
POLICIES: tuple[str, ...] = seats.POLICIES
NS_PER_S = 1_000_000_000
#: Limits of the gate parameters (the node declares the same ranges).
DECISION_PERIOD_RANGE_S = (0.0, 600.0)
HYSTERESIS_RANGE = (0.0, 1.0)

#: One-hot posteriors of the expert, built once (copied per call: callers may keep them).
_ONE_HOT: dict[Maneuver, dict[str, float]] = {
    m: {n: float(n == m.value) for n in MANEUVER_NAMES} for m in MANEUVERS}


class TacticModel(Protocol):
    """What the ``bayes`` policy needs of a network: :class:`TacticTables` (the runtime form)
    or :class:`~bvr_nodes.core.tactics.bayes.TacticSelector` (the fitted one) both qualify."""

    metadata: dict[str, Any]

    def posterior(self, situation: Situation, soft: bool = False) -> dict[str, float]: ...


class DecisionGate:
    """When to re-decide and whether to switch (module docstring, "Decision rule").

    | argument | unit | meaning |
    | --- | --- | --- |
    | period_ns | ns (sim) | time between decisions; 0 = every situation |
    | hysteresis | - | posterior margin a new maneuver needs over the flown one |

    :meth:`update` returns the maneuver to fly and why:

    | why | when |
    | --- | --- |
    | ``first`` | the first situation |
    | ``restart`` | a stamp earlier than the last decision (a new engagement) |
    | ``preempt`` | Tail Escape is the argmax and not flown yet (any time) |
    | ``switch`` | a decision, the argmax beats the flown maneuver by more than the hysteresis |
    | ``keep`` | a decision that kept the flown maneuver (the period restarts) |
    | ``hold`` | between decisions |
    """

    def __init__(self, period_ns: int, hysteresis: float) -> None:
        self.period_ns = period_ns
        self.hysteresis = hysteresis
        self.current: Maneuver | None = None
        self.last_decision_ns: int | None = None

    def reset(self) -> None:
        """Forget the flown maneuver: the next situation decides afresh (``first``)."""
        self.current = None
        self.last_decision_ns = None

    def update(self, stamp_ns: int, posterior: Mapping[str, float]) -> tuple[Maneuver, str]:
        """The maneuver to fly at ``stamp_ns`` and why (class table)."""
        # Ties go to the first maneuver in Table 1 order, as in TacticSelector.decide.
        best = Maneuver(max(MANEUVER_NAMES, key=lambda m: posterior[m]))
        if self.current is None or self.last_decision_ns is None \
                or stamp_ns < self.last_decision_ns:
            why = "first" if self.current is None else "restart"
            return self._set(best, stamp_ns, why)
        if best is Maneuver.TAIL_ESCAPE and self.current is not Maneuver.TAIL_ESCAPE:
            return self._set(best, stamp_ns, "preempt")
        if stamp_ns - self.last_decision_ns < self.period_ns:
            return self.current, "hold"
        if best is not self.current \
                and posterior[best] > posterior[self.current] + self.hysteresis:
            return self._set(best, stamp_ns, "switch")
        return self._set(self.current, stamp_ns, "keep")

    def _set(self, maneuver: Maneuver, stamp_ns: int, why: str) -> tuple[Maneuver, str]:
        self.current, self.last_decision_ns = maneuver, stamp_ns
        return maneuver, why


@dataclass(frozen=True, slots=True)
class Decision:
    """What the tactic layer made of one situation.

    | field | meaning |
    | --- | --- |
    | maneuver | the maneuver flown from now on |
    | why | the gate's reason (:class:`DecisionGate` table) |
    | changed | ``maneuver`` differs from the one flown before (always true for ``first``) |
    | posterior | P(maneuver given this situation) by name, Table 1 order, sums to 1 |
    | setpoint | heading / altitude / speed / ROW / fire for the actor |
    """

    maneuver: Maneuver
    why: str
    changed: bool
    posterior: dict[str, float]
    setpoint: Setpoint


class Tactician:
    """Policy + :class:`DecisionGate` + maneuver library for one aircraft (module docstring).

    | argument | default | meaning |
    | --- | --- | --- |
    | policy | ``bayes`` | ``bayes``, ``expert`` or a doctrine (:data:`POLICIES`) |
    | selector | ``None`` | the network (:class:`TacticModel`); required for ``bayes``, ignored otherwise |
    | soft_evidence | false | ``bayes``: the scores as membership degrees (virtual evidence) |
    | config | ``None`` | maneuver library parameters (:class:`ManeuverConfig`); ``None``: a doctrine's own, a network's from its metadata (``maneuvers``, as it was chosen to be flown), else the defaults |
    | decision_period_s | 1.0 | sim s between decisions, [0, 600]; 0 = every step |
    | hysteresis | 0.1 | posterior margin to switch, [0, 1] |
    | doctrine_config | :class:`~bvr_nodes.core.tactics.doctrines.DoctrineConfig` defaults | doctrines and the disengage: operational area, memory |
    | keep_in_area | ``None`` | ``bayes`` / ``expert``: bend every heading away from the operational area's boundary as the doctrines do (:func:`~bvr_nodes.core.tactics.doctrines.keep_in`); ``None``: as the network's metadata says (``keep_in_area``), else off |
    | expert_threat | ``ignore`` | ``expert``: how the hand rules read the threat parent T (:data:`~bvr_nodes.core.tactics.expert.THREAT_VARIANTS`) |
    | disengage_when_empty | ``None`` | ``bayes`` / ``expert``: disengage when out of missiles (module docstring); ``None``: as the network's metadata says (``bvr-train-tactics --disengage-when-empty`` records it; the shipped network flies with it), else off; the doctrines always do |

    A wrong policy, a missing network or an out-of-range value raises ``ValueError`` naming
    the argument.
    """

    def __init__(self, policy: str = "bayes", selector: TacticModel | None = None, *,
                 soft_evidence: bool = False, config: ManeuverConfig | None = None,
                 decision_period_s: float = 1.0, hysteresis: float = 0.1,
                 doctrine_config: doctrines.DoctrineConfig | None = None,
                 disengage_when_empty: bool | None = None,
                 keep_in_area: bool | None = None, expert_threat: str = "ignore") -> None:
        if policy not in POLICIES:
            raise ValueError(f"policy: {policy!r} is not one of {POLICIES}")
        if policy == "bayes" and selector is None:
            raise ValueError("selector: policy 'bayes' needs a fitted network")
        if expert_threat not in expert.THREAT_VARIANTS:
            raise ValueError(f"expert_threat: {expert_threat!r} is not one of "
                             f"{expert.THREAT_VARIANTS}")
        self.expert_threat = expert_threat
        lo, hi = DECISION_PERIOD_RANGE_S
        if not lo <= decision_period_s <= hi:
            raise ValueError(f"decision_period_s: {decision_period_s} is out of range [{lo}, {hi}]")
        lo, hi = HYSTERESIS_RANGE
        if not lo <= hysteresis <= hi:
            raise ValueError(f"hysteresis: {hysteresis} is out of range [{lo}, {hi}]")
        self.policy = policy
        self.selector = selector if policy == "bayes" else None
        self.soft_evidence = bool(soft_evidence)
        self.doctrine_config = doctrine_config or doctrines.DoctrineConfig()
        self.doctrine = (doctrines.make_doctrine(policy, self.doctrine_config)
                         if policy not in ("bayes", "expert") else None)
        # Unset: as the network says it is flown (its metadata), else off / the defaults.
        flies = getattr(self.selector, "metadata", None) or {}
        if self.doctrine is not None:
            default = self.doctrine.maneuvers
        elif flies.get("maneuvers"):
            try:
                default = ManeuverConfig.from_dict(flies["maneuvers"])
            except (TypeError, ValueError) as exc:
                raise ValueError(f"selector: the network's metadata key 'maneuvers': {exc}"
                                 ) from exc
        else:
            default = ManeuverConfig()
        self.config = config or default
        if disengage_when_empty is None:
            disengage_when_empty = flies.get("disengage_when_empty", False)
        if keep_in_area is None:
            keep_in_area = flies.get("keep_in_area", False)
        self.disengage_when_empty = bool(disengage_when_empty) and self.doctrine is None
        self.keep_in_area = bool(keep_in_area) and self.doctrine is None
        self.decision_period_s = float(decision_period_s)
        self.hysteresis = float(hysteresis)
        self.gate = DecisionGate(round(decision_period_s * NS_PER_S), hysteresis)
        self.track_memory = TrackMemory()

    @classmethod
    def from_network(cls, path: str | Path, **kwargs: object) -> Tactician:
        """A ``bayes`` tactician on the network at ``path``: its runtime tables, the ``.npz``
        beside a ``.bif``/``.xmlbif`` or the ``.npz`` itself (:meth:`TacticTables.load`);
        ``kwargs`` as for the constructor. ``ValueError`` on a missing or bad file."""
        return cls("bayes", TacticTables.load(path), **kwargs)  # type: ignore[arg-type]

    @property
    def current(self) -> Maneuver | None:
        """The maneuver flown now (``None`` before the first situation)."""
        return self.gate.current

    def reset(self) -> None:
        """A new engagement: the next situation decides afresh (a doctrine forgets)."""
        self.gate.reset()
        self.track_memory.reset()
        if self.doctrine is not None:
            self.doctrine.reset()

    def _disengages(self, situation: Situation) -> bool:
        return self.disengage_when_empty and doctrines.out_of_missiles(situation)

    def posterior(self, situation: Situation) -> dict[str, float]:
        """P(maneuver given ``situation``) by name: the network's, or the one-hot of the expert,
        the doctrine or the disengage (a doctrine's as of its last :meth:`decide`)."""
        if self.doctrine is not None:
            return dict(_ONE_HOT[self.doctrine.choose(situation)])
        if self._disengages(situation):
            return dict(_ONE_HOT[Maneuver.TAIL_ESCAPE])
        if self.selector is not None:
            return self.selector.posterior(situation, soft=self.soft_evidence)
        return dict(_ONE_HOT[expert.choose(situation, self.expert_threat)])

    def maneuver_setpoint(self, maneuver: Maneuver, situation: Situation) -> Setpoint:
        """The library's setpoint of ``maneuver`` with this aircraft's T_last and keep-in."""
        t_last = self.track_memory.bearing_rad(situation.time_s, self.config.search_memory_s)
        sp = setpoint(maneuver, situation, self.config, t_last)
        if self.keep_in_area:
            sp = dataclasses.replace(sp, heading_rad=doctrines.keep_in(
                sp.heading_rad, situation, self.doctrine_config))
        return sp

    def decide(self, situation: Situation, stamp_ns: int) -> Decision:
        """Posterior → gate → setpoint for ``situation`` stamped ``stamp_ns`` (sim ns)."""
        self.track_memory.observe(situation)
        if self.doctrine is not None:
            self.doctrine.observe(situation)
        posterior = self.posterior(situation)
        before = self.gate.current
        maneuver, why = self.gate.update(stamp_ns, posterior)
        if self.doctrine is not None:
            sp = self.doctrine.setpoint(maneuver, situation, self.config)
        elif maneuver is Maneuver.TAIL_ESCAPE and self._disengages(situation):
            sp = doctrines.disengage_setpoint(situation, self.config, self.doctrine_config)
        else:
            sp = self.maneuver_setpoint(maneuver, situation)
        return Decision(maneuver, why, maneuver is not before, posterior, sp)
