"""The tournament's tables: per-seat figures over rounds, with intervals clustered by geometry.

A geometry (one seed) is flown twice, once per colour assignment, so its two rounds are not
independent: the independent unit is the geometry. Every interval here treats it so:

| figure | interval |
| --- | --- |
| a rate (win rate, kills, losses per round, hit rate) | Wilson 95 % on the effective sample size n / deff, deff = the design effect of clustering by geometry (the cluster-robust variance of the mean over the binomial one, at least 1) |
| W − L per round | normal 95 % interval of the mean with the cluster-robust variance |

Columns beyond W/D/L: missiles fired per round, and in what share of the rounds with a launch
the seat fired first (who shot first decides most exchanges).

A team tournament (rounds with ``coalitions``) gets :func:`team_table_md` instead: per team
and per aircraft kills, losses and missiles fired per round, shots per kill and duplicated
shots per round (a missile at a target already under a friendly one), counts with the
clustered normal interval.
"""

from __future__ import annotations

import dataclasses
import gzip
import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from bvr_nodes.core.weapons.engagement import DESTROYED, OPERATOR_ERROR, OUT_OF_AREA

#: Two-sided 95 % normal quantile.
Z95 = 1.959963984540054
COLOURS = ("red", "blue")


def read_results(folder: str | Path) -> dict[str, Any]:
    """The ``results.json`` document of a tournament folder, or its gzipped copy
    (``results.json.gz``); ``FileNotFoundError`` naming the folder if it has neither."""
    folder = Path(folder)
    if (folder / "results.json").is_file():
        return json.loads((folder / "results.json").read_text(encoding="utf-8"))
    if (folder / "results.json.gz").is_file():
        return json.loads(gzip.decompress((folder / "results.json.gz").read_bytes()))
    raise FileNotFoundError(f"{folder}: no results.json or results.json.gz")


def wilson(k: float, n: float, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k / n`` (``(0, 1)`` for ``n = 0``); ``n`` may be
    an effective sample size (not an integer)."""
    if n <= 0:
        return 0.0, 1.0
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2.0 * n)) / den
    half = z * math.sqrt(max(p * (1.0 - p), 0.0) / n + z * z / (4.0 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def clustered_mean(values: Sequence[float], clusters: Sequence[int]
                   ) -> tuple[float, float]:
    """(mean, its cluster-robust variance) of ``values`` grouped by ``clusters`` (CR1: the
    G / (G − 1) small-sample factor); variance 0 with fewer than two clusters."""
    n = len(values)
    if n == 0:
        return 0.0, 0.0
    mean = sum(values) / n
    sums: dict[int, float] = {}
    for v, c in zip(values, clusters):
        sums[c] = sums.get(c, 0.0) + (v - mean)
    g = len(sums)
    if g < 2:
        return mean, 0.0
    return mean, sum(x * x for x in sums.values()) / (n * n) * g / (g - 1)


def clustered_rate(values: Sequence[float], clusters: Sequence[int],
                   z: float = Z95) -> tuple[float, float, float]:
    """(rate, low, high) of 0/1 ``values``: Wilson on n / deff (module table)."""
    n = len(values)
    if n == 0:
        return 0.0, 0.0, 1.0
    p, var = clustered_mean(values, clusters)
    binomial = p * (1.0 - p) / n
    deff = max(var / binomial, 1.0) if binomial > 0.0 else 1.0
    lo, hi = wilson(p * n / deff, n / deff, z)
    return p, lo, hi


def net_score(wins: int, draws: int, losses: int, z: float = Z95,
              clusters: Sequence[int] | None = None) -> tuple[float, float, float]:
    """(mean, low, high) of W − L per round (+1 / 0 / −1 a round): the normal interval of the
    mean, cluster-robust when ``clusters`` gives each round's geometry in the order wins,
    draws, losses (``(0, -1, 1)`` without rounds)."""
    n = wins + draws + losses
    if n <= 0:
        return 0.0, -1.0, 1.0
    if clusters is None:
        mean = (wins - losses) / n
        var = max((wins + losses) / n - mean * mean, 0.0) / n
    else:
        mean, var = clustered_mean([1.0] * wins + [0.0] * draws + [-1.0] * losses, clusters)
    half = z * math.sqrt(var)
    return mean, max(-1.0, mean - half), min(1.0, mean + half)


def _fmt_rate(values: Sequence[float], clusters: Sequence[int]) -> str:
    p, lo, hi = clustered_rate(values, clusters)
    return f"{p:.2f} [{lo:.2f}, {hi:.2f}]"


@dataclasses.dataclass
class SeatStats:
    """One seat's figures over a set of rounds (one row of ``table.md``): per round it
    keeps the geometry (cluster) and each 0/1 or count figure."""

    seeds: list[int] = dataclasses.field(default_factory=list)
    score: list[float] = dataclasses.field(default_factory=list)  # +1 win, 0 draw, -1 loss
    kills: list[float] = dataclasses.field(default_factory=list)
    destroyed: list[float] = dataclasses.field(default_factory=list)
    operator_errors: list[float] = dataclasses.field(default_factory=list)
    out_of_area: int = 0
    launches: list[int] = dataclasses.field(default_factory=list)
    first_shot: list[tuple[int, float]] = dataclasses.field(default_factory=list)
    shot_hits: list[tuple[int, float]] = dataclasses.field(default_factory=list)
    launch_ranges_m: list[float] = dataclasses.field(default_factory=list)
    miss_reasons: dict[str, int] = dataclasses.field(default_factory=dict)
    misses: int = 0

    @property
    def rounds(self) -> int:
        return len(self.seeds)

    def add(self, r: dict, seat: str) -> None:
        """Count round ``r`` (a results.json round) for ``seat``."""
        for colour in COLOURS:
            if r["seats"][colour] != seat:
                continue
            other = COLOURS[1 - COLOURS.index(colour)]
            seed = int(r["seed"])
            self.seeds.append(seed)
            result = (r["outcome"] or {}).get(colour, "draw")
            self.score.append({"win": 1.0, "loss": -1.0}.get(result, 0.0))
            # 1v1: the opponent destroyed means one of our missiles did it.
            self.kills.append(float(r["status"][other] == DESTROYED))
            self.destroyed.append(float(r["losses"][colour] == DESTROYED))
            self.operator_errors.append(float(r["losses"][colour] == OPERATOR_ERROR))
            self.out_of_area += r["losses"][colour] == OUT_OF_AREA
            own = [x for x in r["launches"] if x["aircraft"] == colour]
            self.launches.append(len(own))
            self.launch_ranges_m += [x["range_m"] for x in own]
            if r["launches"]:
                first = min(r["launches"], key=lambda x: (x["time_s"], x["missile_id"]))
                self.first_shot.append((seed, float(first["aircraft"] == colour)))
            hit_ids = {h["missile_id"] for h in r["hits"] if h["aircraft"] == colour}
            self.shot_hits += [(seed, float(x["missile_id"] in hit_ids)) for x in own]
            for m in r["misses"]:
                if m["aircraft"] == colour:
                    self.misses += 1
                    self.miss_reasons[m["reason"]] = self.miss_reasons.get(m["reason"], 0) + 1

    @property
    def wins(self) -> int:
        return sum(s > 0 for s in self.score)

    @property
    def draws(self) -> int:
        return sum(s == 0 for s in self.score)

    @property
    def losses(self) -> int:
        return sum(s < 0 for s in self.score)

    @property
    def hits(self) -> int:
        return int(sum(h for _, h in self.shot_hits))

    def row(self) -> list[str]:
        n, seeds = self.rounds, self.seeds
        kills, lost = sum(self.kills), sum(self.destroyed)
        exchange = f"{kills / lost:.2f}" if lost else ("inf" if kills else "-")
        mean_range = (f"{sum(self.launch_ranges_m) / len(self.launch_ranges_m) / 1000.0:.1f}"
                      if self.launch_ranges_m else "-")
        mean, lo, hi = net_score(0, 0, 0) if not n else _net_of(self.score, seeds)
        first = (_fmt_rate([f for _, f in self.first_shot], [s for s, _ in self.first_shot])
                 if self.first_shot else "-")
        hit_rate = (_fmt_rate([h for _, h in self.shot_hits], [s for s, _ in self.shot_hits])
                    if self.shot_hits else "-")
        return [str(n), f"{self.wins}/{self.draws}/{self.losses}",
                f"{mean:+.2f} [{lo:+.2f}, {hi:+.2f}]",
                _fmt_rate([float(s > 0) for s in self.score], seeds),
                _fmt_rate(self.kills, seeds), _fmt_rate(self.destroyed, seeds),
                _fmt_rate(self.operator_errors, seeds),
                f"{self.out_of_area / n if n else 0.0:.2f}", exchange,
                f"{sum(self.launches) / n if n else 0.0:.2f}", first, hit_rate, mean_range]


def _net_of(score: Sequence[float], seeds: Sequence[int]) -> tuple[float, float, float]:
    mean, var = clustered_mean(score, seeds)
    half = Z95 * math.sqrt(var)
    return mean, max(-1.0, mean - half), min(1.0, mean + half)


STAT_HEADER = ["rounds", "W/D/L", "W − L / round [95 %]", "win rate [95 %]",
               "kills / round [95 %]", "engagement losses / round [95 %]",
               "operator errors / round [95 %]", "out of area / round", "exchange ratio",
               "missiles fired / round", "fired first [95 %]", "hit rate [95 %]",
               "mean launch range km"]


def _markdown(header: list[str], rows: Iterable[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows]) + "\n"


def seat_stats(rounds: Iterable[dict], seat: str) -> SeatStats:
    """``seat``'s :class:`SeatStats` over ``rounds``."""
    s = SeatStats()
    for r in rounds:
        s.add(r, seat)
    return s


def _fmt_mean(values: Sequence[float], clusters: Sequence[int]) -> str:
    """Mean per round with its cluster-robust normal 95 % interval (at least 0: counts)."""
    mean, var = clustered_mean(values, clusters)
    half = Z95 * math.sqrt(var)
    return f"{mean:.2f} [{max(0.0, mean - half):.2f}, {mean + half:.2f}]"


@dataclasses.dataclass
class TeamStats:
    """One seat's figures as a team (or as one aircraft of it: ``aircraft``) over team rounds
    (results.json rounds with ``coalitions``); per round the geometry and each count."""

    aircraft: str | None = None
    seeds: list[int] = dataclasses.field(default_factory=list)
    score: list[float] = dataclasses.field(default_factory=list)
    kills: list[float] = dataclasses.field(default_factory=list)
    destroyed: list[float] = dataclasses.field(default_factory=list)
    operator_errors: list[float] = dataclasses.field(default_factory=list)
    out_of_area: list[float] = dataclasses.field(default_factory=list)
    launches: list[float] = dataclasses.field(default_factory=list)
    duplicates: list[float] = dataclasses.field(default_factory=list)
    shot_hits: list[tuple[int, float]] = dataclasses.field(default_factory=list)

    def add(self, r: dict, seat: str) -> None:
        """Count team round ``r`` for ``seat`` (its coalition, or its aircraft ``aircraft``)."""
        coalition = r["coalitions"]
        for side in COLOURS:
            if r["seats"][side] != seat:
                continue
            if self.aircraft is not None and coalition.get(self.aircraft) != side:
                continue
            seed = int(r["seed"])
            self.seeds.append(seed)
            mine = ({self.aircraft} if self.aircraft is not None
                    else {n for n, c in coalition.items() if c == side})
            self.score.append(SCORE.get((r["outcome"] or {}).get(side, "draw"), 0.0))
            self.kills.append(float(sum(h["aircraft"] in mine for h in r["hits"])))
            status = [r["status"][n] for n in mine]
            self.destroyed.append(float(status.count(DESTROYED)))
            self.operator_errors.append(float(status.count(OPERATOR_ERROR)))
            self.out_of_area.append(float(status.count(OUT_OF_AREA)))
            own = [x for x in r["launches"] if x["aircraft"] in mine]
            self.launches.append(float(len(own)))
            self.duplicates.append(float(sum(bool(x.get("duplicate")) for x in own)))
            hit_ids = {h["missile_id"] for h in r["hits"] if h["aircraft"] in mine}
            self.shot_hits += [(seed, float(x["missile_id"] in hit_ids)) for x in own]

    def row(self) -> list[str]:
        n, seeds = len(self.seeds), self.seeds
        if not n:
            return ["0", *["-"] * (len(TEAM_HEADER) - 1)]
        kills, shots = sum(self.kills), sum(self.launches)
        per_kill = f"{shots / kills:.2f}" if kills else "- (no kill)"
        mean, lo, hi = _net_of(self.score, seeds)
        hit_rate = (_fmt_rate([h for _, h in self.shot_hits], [s for s, _ in self.shot_hits])
                    if self.shot_hits else "-")
        wins = sum(x > 0 for x in self.score)
        draws = sum(x == 0 for x in self.score)
        return [str(n), f"{wins}/{draws}/{n - wins - draws}",
                f"{mean:+.2f} [{lo:+.2f}, {hi:+.2f}]",
                _fmt_mean(self.kills, seeds), _fmt_mean(self.destroyed, seeds),
                _fmt_mean(self.operator_errors, seeds), f"{sum(self.out_of_area) / n:.2f}",
                _fmt_mean(self.launches, seeds), per_kill, _fmt_mean(self.duplicates, seeds),
                hit_rate]


TEAM_HEADER = ["rounds", "W/D/L", "W − L / round [95 %]", "kills / round [95 %]",
               "engagement losses / round [95 %]", "operator errors / round [95 %]",
               "out of area / round", "missiles fired / round [95 %]", "shots per kill",
               "duplicated shots / round [95 %]", "hit rate [95 %]"]


def team_stats(rounds: Iterable[dict], seat: str, aircraft: str | None = None) -> TeamStats:
    """``seat``'s :class:`TeamStats` over team ``rounds`` (of one of its aircraft with
    ``aircraft``)."""
    s = TeamStats(aircraft)
    for r in rounds:
        s.add(r, seat)
    return s


def team_table_md(doc: dict) -> str:
    """``table.md`` of a team tournament (rounds with ``coalitions``): per pairing and seat
    the team's figures, per seat over all pairings, per aircraft of each seat, and the
    missiles (a pure function of the document)."""
    st, rounds, seats = doc["settings"], doc["rounds"], doc["settings"]["seats"]
    pairings = list(dict.fromkeys(tuple(r["pairing"]) for r in rounds))
    per_pair = []
    for a, b in pairings:
        rs = [r for r in rounds if tuple(r["pairing"]) == (a, b)]
        per_pair += [[f"{a} vs {b}", seat, *team_stats(rs, seat).row()] for seat in (a, b)]
    overall = [[seat, *team_stats(rounds, seat).row()] for seat in seats]
    names = list(dict.fromkeys(n for r in rounds for n in r["coalitions"]))
    per_aircraft = []
    for seat in seats:
        for n in names:
            s = team_stats(rounds, seat, n)
            if s.seeds:
                per_aircraft.append([seat, n, *s.row()])
    reasons = []
    for seat in seats:
        own = [x for r in rounds for x in r["launches"] if x["seat"] == seat]
        hits = sum(h["seat"] == seat for r in rounds for h in r["hits"])
        why: dict[str, int] = {}
        for r in rounds:
            for m in r["misses"]:
                if m["seat"] == seat:
                    why[m["reason"]] = why.get(m["reason"], 0) + 1
        text = ", ".join(f"{k} {v}" for k, v in sorted(why.items())) or "-"
        reasons.append([seat, str(len(own)), str(hits), text,
                        str(len(own) - hits - sum(why.values()))])
    sizes = "v".join(str(sum(c == side for c in rounds[0]["coalitions"].values()))
                     for side in COLOURS) if rounds else "-"
    head = (f"# bvr-tournament, teams ({sizes}): {', '.join(seats)}; {st['rounds']} rounds per "
            f"pairing, seeds {st['seed']}..{st['seed'] + max(st['rounds'] - 1, 0) // 2} (each "
            f"geometry flown with both colour assignments), {st['max_time_s']:g} s, controller "
            f"{st['controller']}\n\n"
            "A seat flies every aircraft of its coalition. Intervals are 95 % and clustered by "
            "geometry (its two colour games are one unit): W − L per round and the counts per "
            "round the cluster-robust normal interval, the hit rate Wilson on the effective "
            "sample size. Engagement loss: an aircraft destroyed by a missile; shots per kill: "
            "missiles fired / kills over all rounds; duplicated shot: a missile fired at a "
            "target already under a friendly missile (in flight, the shooter's own included).\n")
    return (head + "\n## Per pairing, per team\n\n"
            + _markdown(["pairing", "seat", *TEAM_HEADER], per_pair)
            + "\n## Per seat, all pairings, per team\n\n" + _markdown(["seat", *TEAM_HEADER],
                                                                      overall)
            + "\n## Per aircraft (all pairings; the aircraft's rounds in that seat)\n\n"
            + _markdown(["seat", "aircraft", *TEAM_HEADER], per_aircraft)
            + "\n## Missiles\n\n"
            + _markdown(["seat", "launches", "hits", "misses by reason",
                         "in flight at the end (the round ended first)"], reasons))


def table_md(doc: dict) -> str:
    """``table.md`` of a results.json document (a pure function of it): the 1v1 tables, or a
    team tournament's (:func:`team_table_md`)."""
    st = doc["settings"]
    rounds = doc["rounds"]
    if any("coalitions" in r for r in rounds):
        return team_table_md(doc)
    seats = st["seats"]
    pairings = list(dict.fromkeys(tuple(r["pairing"]) for r in rounds))
    per_pair = []
    for a, b in pairings:
        rs = [r for r in rounds if tuple(r["pairing"]) == (a, b)]
        for seat in (a, b):
            per_pair.append([f"{a} vs {b}", seat, *seat_stats(rs, seat).row()])
    overall, reasons = [], []
    for seat in seats:
        s = seat_stats(rounds, seat)
        overall.append([seat, *s.row()])
        why = ", ".join(f"{k} {v}" for k, v in sorted(s.miss_reasons.items())) or "-"
        unresolved = sum(s.launches) - s.hits - s.misses
        reasons.append([seat, str(sum(s.launches)), str(s.hits), why, str(unresolved)])
    head = (f"# bvr-tournament: {', '.join(seats)}; {st['rounds']} rounds per pairing, "
            f"seeds {st['seed']}..{st['seed'] + max(st['rounds'] - 1, 0) // 2} (each geometry "
            f"flown with both colour assignments), {st['max_time_s']:g} s, controller "
            f"{st['controller']}\n\n"
            "Intervals are 95 % and clustered by geometry (its two colour games are one unit): "
            "rates Wilson on the effective sample size, W − L per round (a win +1, a loss −1) "
            "the cluster-robust normal interval. Engagement loss: destroyed by a missile; "
            "operator error: crashed without one; exchange ratio: kills / engagement losses; "
            "fired first: share of the rounds with a launch in which the seat launched first; "
            "hit rate: hits / launches.\n")
    return (head + "\n## Per pairing\n\n" + _markdown(["pairing", "seat", *STAT_HEADER], per_pair)
            + "\n## Per seat, all pairings\n\n" + _markdown(["seat", *STAT_HEADER], overall)
            + "\n## Missiles\n\n"
            + _markdown(["seat", "launches", "hits", "misses by reason",
                         "in flight at the end (the round ended first)"], reasons))


SCORE = {"win": 1.0, "draw": 0.0, "loss": -1.0}


def scores_by_round(rounds: Iterable[dict], seat: str) -> dict[tuple[int, str, str], float]:
    """(seed, colour of ``seat``, opponent) → ``seat``'s score (+1 / 0 / −1) in every round it
    flew."""
    out = {}
    for r in rounds:
        for colour, s in r["seats"].items():
            if s == seat:
                other = next(v for c, v in r["seats"].items() if c != colour)
                out[(int(r["seed"]), colour, other)] = SCORE[(r["outcome"] or {}).get(
                    colour, "draw")]
    return out


def paired_effect(rounds_a: Iterable[dict], seat_a: str, rounds_b: Iterable[dict],
                  seat_b: str) -> dict[str, tuple[int, float, float, float]]:
    """Per opponent, the paired difference of W − L per round, ``seat_b`` (in ``rounds_b``)
    minus ``seat_a`` (in ``rounds_a``), over the rounds both flew on the same geometry, colour
    and opponent: (rounds, mean, low, high), the 95 % interval clustered by geometry; the
    key ``"all"`` pools the opponents. The runner is deterministic, so the two fly the same
    round until their decisions differ."""
    a, b = scores_by_round(rounds_a, seat_a), scores_by_round(rounds_b, seat_b)
    common = sorted(set(a) & set(b))
    groups: dict[str, list[tuple[int, float]]] = {}
    for k in common:
        d = (k[0], b[k] - a[k])
        groups.setdefault(k[2], []).append(d)
        groups.setdefault("all", []).append(d)
    out = {}
    for opponent, rows in groups.items():
        mean, var = clustered_mean([d for _, d in rows], [s for s, _ in rows])
        half = Z95 * math.sqrt(var)
        out[opponent] = (len(rows), mean, mean - half, mean + half)
    return out


def compare_md(folder_a: str | Path, seat_a: str, folder_b: str | Path, seat_b: str) -> str:
    """The paired effect (:func:`paired_effect`) of ``seat_b`` in ``folder_b`` over ``seat_a``
    in ``folder_a`` as a markdown table, one row per opponent and the pooled row."""
    effect = paired_effect(read_results(folder_a)["rounds"], seat_a,
                           read_results(folder_b)["rounds"], seat_b)
    if not effect:
        raise ValueError(f"{folder_a} ({seat_a}) and {folder_b} ({seat_b}): no round in common "
                         "(other seeds, seats or opponents?)")
    rows = [[opp, str(n), f"{m:+.3f} [{lo:+.3f}, {hi:+.3f}]"]
            for opp, (n, m, lo, hi) in sorted(effect.items(), key=lambda x: x[0] == "all")]
    return (f"Paired W − L per round, {seat_b} ({folder_b}) − {seat_a} ({folder_a}), same "
            "geometry, colour and opponent; 95 % intervals clustered by geometry.\n\n"
            + _markdown(["opponent", "rounds", "Δ (W − L) / round [95 %]"], rows))


def compare_main(argv: Sequence[str]) -> int:
    """``bvr-tournament compare FOLDER_A SEAT_A FOLDER_B SEAT_B``: print :func:`compare_md`;
    exit 2 on bad arguments or unreadable folders."""
    import sys

    if len(argv) != 4:
        print("usage: bvr-tournament compare FOLDER_A SEAT_A FOLDER_B SEAT_B", file=sys.stderr)
        return 2
    try:
        print(compare_md(*argv), end="")
    except (OSError, ValueError, KeyError) as exc:
        print(f"bvr-tournament compare: {exc}", file=sys.stderr)
        return 2
    return 0


def summarize_main(argv: Sequence[str]) -> int:
    """``bvr-tournament summarize FOLDER``: print the tables of a finished tournament again
    (:func:`table_md` of its ``results.json`` or ``results.json.gz``, as ``table.md`` has
    them); exit 2 on bad arguments or an unreadable folder."""
    import sys

    if len(argv) != 1 or argv[0].startswith("-"):
        print("usage: bvr-tournament summarize FOLDER", file=sys.stderr)
        return 2
    try:
        print(table_md(read_results(argv[0])), end="")
    except (OSError, ValueError, KeyError) as exc:
        print(f"bvr-tournament summarize: {exc}", file=sys.stderr)
        return 2
    return 0


def pool(docs: Sequence[dict]) -> dict:
    """One results.json document of runs that differ only in their seeds and follow each
    other (run ``i + 1``'s first geometry right after run ``i``'s last, the same rounds per
    pairing, seats and settings otherwise): rounds re-numbered in order. ``ValueError``
    naming the setting that differs."""
    if not docs:
        raise ValueError("no runs to pool")
    first = docs[0]["settings"]
    rounds: list[dict] = []
    seed = first["seed"]
    for i, d in enumerate(docs):
        st = d["settings"]
        for k in sorted(set(first) | set(st)):
            if k not in ("seed", "rounds") and first.get(k) != st.get(k):
                raise ValueError(f"run {i}: settings.{k} differs from run 0's")
        if st["rounds"] % 2 or st["seed"] != seed:
            raise ValueError(f"run {i}: seed {st['seed']} with {st['rounds']} rounds per "
                             f"pairing does not follow on (expected seed {seed}, even rounds)")
        seed += st["rounds"] // 2
        rounds += [dict(r, round=len(rounds) + j) for j, r in enumerate(d["rounds"])]
    total = sum(d["settings"]["rounds"] for d in docs)
    return {**docs[0], "settings": {**first, "rounds": total}, "rounds": rounds}


def pool_main(argv: Sequence[str]) -> int:
    """``bvr-tournament pool OUT FOLDER...``: write :func:`pool`'s results.json.gz and
    table.md into ``OUT``; exit 2 on bad arguments or runs that do not pool."""
    import sys

    if len(argv) < 2:
        print("usage: bvr-tournament pool OUT FOLDER...", file=sys.stderr)
        return 2
    try:
        doc = pool([read_results(f) for f in argv[1:]])
    except (OSError, ValueError, KeyError) as exc:
        print(f"bvr-tournament pool: {exc}", file=sys.stderr)
        return 2
    out = Path(argv[0])
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json.gz").write_bytes(
        gzip.compress((json.dumps(doc, indent=1) + "\n").encode("utf-8"), mtime=0))
    (out / "table.md").write_text(table_md(doc), encoding="utf-8")
    print(table_md(doc), end="")
    return 0
