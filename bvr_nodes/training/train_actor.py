"""``bvr-train-actor``: train a PHP-ROW (or comparison) actor; every Args field is a flag.

``bvr-train-actor --recipe config/actor_recipe.yaml`` runs a recipe's phases end to end
(:mod:`bvr_nodes.training.recipe`); the other flags given with it override every phase.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys

from bvr_nodes.training.ppo import Args, train


def _parser(with_defaults: bool = True) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bvr-train-actor", description=__doc__,
        argument_default=None if with_defaults else argparse.SUPPRESS)
    for f in dataclasses.fields(Args):
        flag = "--" + f.name.replace("_", "-")
        default = f.default if with_defaults else argparse.SUPPRESS
        if f.type in (bool, "bool"):
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=default)
        else:
            kind = {"int": int, "float": float, "str": str}.get(str(f.type), str)
            parser.add_argument(flag, type=kind, default=default)
    return parser


def parse_args(argv: list[str] | None = None) -> Args:
    parser = _parser()
    ns = parser.parse_args(argv)
    try:
        return Args(**vars(ns))
    except ValueError as exc:
        parser.error(str(exc))


def given_flags(argv: list[str] | None = None) -> dict:
    """The Args fields set on the command line (not left at their defaults)."""
    return vars(_parser(with_defaults=False).parse_args(argv))


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if not args.recipe:
        run_dir = train(args)
        print(f"run finished: {run_dir}")
        return 0
    from bvr_nodes.core.common.config import ConfigError
    from bvr_nodes.training.recipe import load_recipe, run_recipe

    overrides = given_flags(argv)
    overrides.pop("recipe")
    out_dir = overrides.pop("out_dir", None)
    try:
        recipe = load_recipe(args.recipe)
        seed = overrides.get("seed", recipe.phase_args()[0].seed)
        out_dir = out_dir or os.path.join("runs", f"{recipe.name}__seed{seed}")
        recipe.phase_args(overrides, out_dir)  # bad overrides fail before anything runs
        with open(args.recipe, encoding="utf-8") as fh:
            source = fh.read()
        actor = run_recipe(recipe, out_dir, overrides, source)
    except ConfigError as exc:
        print(f"bvr-train-actor: {exc}", file=sys.stderr)
        return 2
    print(f"recipe finished: {actor}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
