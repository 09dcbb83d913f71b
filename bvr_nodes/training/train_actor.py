"""``bvr-train-actor``: train a PHP-ROW (or comparison) actor; every Args field is a flag."""

from __future__ import annotations

import argparse
import dataclasses
import sys

from bvr_nodes.training.ppo import Args, train


def parse_args(argv: list[str] | None = None) -> Args:
    parser = argparse.ArgumentParser(prog="bvr-train-actor", description=__doc__)
    for f in dataclasses.fields(Args):
        flag = "--" + f.name.replace("_", "-")
        if f.type in (bool, "bool"):
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=f.default)
        else:
            kind = {"int": int, "float": float, "str": str}.get(str(f.type), str)
            parser.add_argument(flag, type=kind, default=f.default)
    ns = parser.parse_args(argv)
    try:
        return Args(**vars(ns))
    except ValueError as exc:
        parser.error(str(exc))


def main(argv: list[str] | None = None) -> int:
    run_dir = train(parse_args(argv))
    print(f"run finished: {run_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
