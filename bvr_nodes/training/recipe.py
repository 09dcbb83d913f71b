"""A training recipe: the phases that make an actor, run end to end by ``bvr-train-actor --recipe``.

A recipe file (YAML, ``config/actor_recipe.yaml`` is the shipped actor's) names the phases in
order. Each phase is one :func:`bvr_nodes.training.ppo.train` run whose settings are the
``defaults``, then every earlier phase's ``args``, then its own: a phase lists only what it
changes. Keys are :class:`~bvr_nodes.training.ppo_args.Args` fields (a flag's name with ``_``); an
unknown key is an error naming it.

| phase ``start`` | what the phase starts from |
| --- | --- |
| ``scratch`` | a new policy (the first phase) |
| ``continue`` | the previous phase's checkpoint: model, optimiser, reward normaliser and step count, the schedule then following this phase's ``total_timesteps`` (a copy of its folder, as ``cp -r`` in the old script) |
| ``actor`` | the previous phase's actor as ``--init-actor``: its policy mean, a fresh critic and optimiser |

Run layout: ``<out>/<phase>/`` is each phase's run folder (``progress.csv``, ``tb/``,
``checkpoint.pt``, ``actor.pt``) plus ``phase.json`` once the phase is complete;
``<out>/actor.pt`` + ``actor.json`` is the recipe's actor, its metadata holding the recipe, each
phase's settings, steps and wall time, and (``evaluation_cases`` > 0) the evaluation and flight
checks of ``bvr-eval-actor``. ``tensorboard --logdir <out>`` shows every phase.

Resume: rerunning the same command skips complete phases, resumes the interrupted one from its
checkpoint and goes on. A complete phase whose recorded settings differ from the recipe's now
is an error (the folder belongs to another recipe). Flags given with ``--recipe`` override every
phase (``--seed 2`` for a rerun, ``--ray --workers 8`` for a cluster); of them, only the
:data:`RUN_FIELDS` may change between an interrupted run and its resume.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
from dataclasses import dataclass, field
from typing import Any

from bvr_nodes.core.common.config import ConfigError, load_yaml
from bvr_nodes.training.ppo import Args, train

STARTS = ("scratch", "continue", "actor")
#: Args fields that change where and how fast a phase runs, not what it learns (num_envs
#: changes the rollout's shape, not the PPO math: docs/training.md has the learning curves).
RUN_FIELDS = frozenset({"vector", "workers", "ray", "ray_address", "num_envs", "torch_threads",
                        "out_dir", "run_name", "checkpoint_every", "init_actor", "recipe"})
PHASE_DONE = "phase.json"


@dataclass(frozen=True)
class Phase:
    """One training run of a recipe."""

    name: str
    """folder name of the phase's run (letters, digits, ``_``, ``-``)"""
    start: str
    """scratch | continue | actor (module docstring)"""
    args: dict[str, Any] = field(default_factory=dict)
    """Args fields this phase changes from the one before"""
    why: str = ""
    """one line: what the phase is for"""


@dataclass(frozen=True)
class Recipe:
    """A recipe file (module docstring)."""

    name: str
    """the default output folder is ``runs/<name>__seed<seed>``"""
    phases: tuple[Phase, ...]
    defaults: dict[str, Any] = field(default_factory=dict)
    """Args fields of every phase unless a phase changes them"""
    evaluation_cases: int = 200
    """cases of ``bvr-eval-actor`` run on the final actor, with its flight checks (0: none)"""
    description: str = ""

    def phase_args(self, overrides: dict[str, Any] | None = None,
                   out_dir: str = "runs") -> list[Args]:
        """Each phase's Args: defaults, then the phases' changes in order, then ``overrides``."""
        settings = dict(self.defaults)
        out = []
        for i, p in enumerate(self.phases):
            settings.update(p.args)
            merged = {**settings, **(overrides or {}), "out_dir": out_dir, "run_name": p.name}
            if p.start == "actor":
                merged["init_actor"] = os.path.join(out_dir, self.phases[i - 1].name, "actor.pt")
            try:
                out.append(Args(**merged))
            except ValueError as exc:
                raise ConfigError(f"recipe {self.name!r} phase {p.name!r}: {exc}") from None
        return out


def load_recipe(path: str | os.PathLike) -> Recipe:
    """Read and check a recipe file; :class:`ConfigError` names the key or phase at fault."""
    data = load_yaml(path, "recipe file")
    where = f"recipe file {os.fspath(path)}"
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping with name and phases")
    _known(data, {f.name for f in dataclasses.fields(Recipe)}, where)
    arg_names = {f.name for f in dataclasses.fields(Args)}
    # The runner sets these per phase; a recipe may set every other Args field.
    arg_names -= {"out_dir", "run_name", "init_actor", "recipe"}
    defaults = data.get("defaults") or {}
    _known(defaults, arg_names, f"{where} defaults")
    phases = []
    for i, p in enumerate(data.get("phases") or []):
        at = f"{where} phase {i + 1}"
        if not isinstance(p, dict):
            raise ConfigError(f"{at}: expected a mapping with name, start and args")
        _known(p, {f.name for f in dataclasses.fields(Phase)}, at)
        name, start = str(p.get("name", "")), p.get("start")
        if not name or not all(c.isalnum() or c in "_-" for c in name):
            raise ConfigError(f"{at}: name must be letters, digits, _ or -, got {name!r}")
        if start not in STARTS:
            raise ConfigError(f"{at} ({name}): start must be one of {STARTS}, got {start!r}")
        if (start == "scratch") != (i == 0):
            raise ConfigError(f"{at} ({name}): the first phase, and only it, starts from scratch")
        _known(p.get("args") or {}, arg_names, f"{at} ({name}) args")
        phases.append(Phase(name=name, start=start, args=dict(p.get("args") or {}),
                            why=str(p.get("why", ""))))
    if not phases:
        raise ConfigError(f"{where}: no phases")
    if len({p.name for p in phases}) != len(phases):
        raise ConfigError(f"{where}: phase names must differ")
    recipe = Recipe(name=str(data.get("name", "")), phases=tuple(phases), defaults=dict(defaults),
                    evaluation_cases=int(data.get("evaluation_cases", 200)),
                    description=str(data.get("description", "")))
    if not recipe.name:
        raise ConfigError(f"{where}: name is missing")
    recipe.phase_args()  # every phase's settings are valid Args before anything runs
    return recipe


def _known(mapping: Any, allowed: set[str] | frozenset[str], where: str) -> None:
    if not isinstance(mapping, dict):
        raise ConfigError(f"{where}: expected a mapping")
    unknown = sorted(set(mapping) - set(allowed))
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {', '.join(map(str, unknown))}")


def learning_settings(args: Args) -> dict[str, Any]:
    """The Args fields that decide what a phase learns (all but :data:`RUN_FIELDS`)."""
    return {k: v for k, v in dataclasses.asdict(args).items() if k not in RUN_FIELDS}


def run_recipe(recipe: Recipe, out_dir: str, overrides: dict[str, Any] | None = None,
               source: str = "") -> str:
    """Run every phase not yet complete, then write ``<out_dir>/actor.pt``; returns its path.

    ``source`` is the recipe file's text, stored with the actor."""
    all_args = recipe.phase_args(overrides, out_dir)
    os.makedirs(out_dir, exist_ok=True)
    ray_started = False
    if any(a.ray for a in all_args):  # once for all phases, not a Ray start per phase
        from bvr_nodes.training.vector import init_ray

        ray_started = init_ray(all_args[0].ray_address, all_args[0].workers)
    try:
        done: list[dict[str, Any]] = []
        for i, args in enumerate(all_args):
            done.append(_run_phase(recipe, i, args, out_dir, done[-1] if done else None))
    finally:
        if ray_started:
            import ray

            ray.shutdown()
    last = os.path.join(out_dir, recipe.phases[-1].name)
    with open(os.path.join(last, "actor.json"), encoding="utf-8") as fh:
        meta = json.load(fh)
    actor = os.path.join(out_dir, "actor.pt")
    shutil.copyfile(os.path.join(last, "actor.pt"), actor)
    meta["recipe"] = {"name": recipe.name, "source": source, "phases": done,
                      "total_steps": sum(d["steps"] for d in done),
                      "wall_s": round(sum(d["wall_s"] for d in done), 1)}
    meta.pop("hidden", None)  # save_actor's own field; rewritten below from the same file
    with open(os.path.join(out_dir, "actor.json"), "w", encoding="utf-8") as fh:
        json.dump({"hidden": all_args[-1].hidden, **meta}, fh, indent=2, sort_keys=True)
    if recipe.evaluation_cases > 0:
        from bvr_nodes.training.evaluate import main as evaluate

        code = evaluate([actor, "--cases", str(recipe.evaluation_cases), "--out",
                         os.path.join(out_dir, "eval"), "--write-metadata"])
        if code:
            raise RuntimeError(f"bvr-eval-actor {actor} failed with exit status {code}")
    return actor


def _run_phase(recipe: Recipe, i: int, args: Args, out_dir: str,
               previous: dict[str, Any] | None) -> dict[str, Any]:
    """Run (or resume, or skip as complete) phase ``i``; returns what ``phase.json`` holds:
    its steps and wall time (its own, not those a ``continue`` phase carries over), the
    global step it ended at, and its learning settings."""
    phase = recipe.phases[i]
    run_dir = os.path.join(out_dir, phase.name)
    marker = os.path.join(run_dir, PHASE_DONE)
    wanted = learning_settings(args)
    if os.path.isfile(marker):
        with open(marker, encoding="utf-8") as fh:
            done = json.load(fh)
        if done["settings"] != json.loads(json.dumps(wanted)):
            changed = sorted(k for k in wanted if done["settings"].get(k) != wanted[k])
            raise ConfigError(f"{run_dir} was trained with other settings ({', '.join(changed)}) "
                              "than the recipe's now: another recipe's folder? Use another "
                              "--out-dir")
        print(f"phase {i + 1}/{len(recipe.phases)} {phase.name}: complete, skipped")
        return done
    if phase.start == "continue" and not os.path.isdir(run_dir):
        previous = os.path.join(out_dir, recipe.phases[i - 1].name)
        tmp = run_dir + ".copy"
        shutil.rmtree(tmp, ignore_errors=True)  # a copy cut short by an interruption
        # The checkpoint and the CSV continue; TensorBoard keeps each phase's own events.
        shutil.copytree(previous, tmp, ignore=shutil.ignore_patterns("tb", PHASE_DONE))
        os.replace(tmp, run_dir)  # atomic: the folder exists only once complete
    print(f"phase {i + 1}/{len(recipe.phases)} {phase.name} ({phase.start}): {phase.why}")
    train(args)
    with open(os.path.join(run_dir, "actor.json"), encoding="utf-8") as fh:
        meta = json.load(fh)  # the checkpoint's totals: across interruptions
    carried = previous if phase.start == "continue" else {"global_step": 0, "wall_total_s": 0.0}
    done = {"phase": phase.name, "start": phase.start, "global_step": int(meta["global_step"]),
            "steps": int(meta["global_step"]) - carried["global_step"],
            "wall_total_s": float(meta["wall_s"]),
            "wall_s": round(float(meta["wall_s"]) - carried["wall_total_s"], 1),
            "settings": wanted}
    tmp = marker + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(done, fh, indent=2, sort_keys=True, default=str)
    os.replace(tmp, marker)
    return json.loads(json.dumps(done, default=str))
