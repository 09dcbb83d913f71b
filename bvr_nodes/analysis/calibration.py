"""``bvr-calibration``: the reliability diagram of a fitted tactic network.

Reads the ``evaluation`` that ``bvr-train-tactics`` wrote into a network's ``.json`` (the
reliability bins of the held-out rows, :func:`bvr_nodes.training.train_tactics.calibration`)
and draws, per evidence kind (``full``: hard states, ``soft``: membership degrees), the
accuracy of the argmax against its probability per bin, with the bin counts below and the
expected calibration error (ECE) in the title. A calibrated network lies on the diagonal.

Usage: ``bvr-calibration [bvr_nodes/models/tactics.json] --out reliability.png``
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from bvr_nodes.models import model_path

KINDS: tuple[str, ...] = ("full", "soft")


def plot_reliability(metadata: Mapping[str, Any], out: str | Path, title: str = "") -> Path:
    """Draw the reliability diagram of ``metadata['evaluation']`` to ``out`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ev = metadata["evaluation"]
    fig, axes = plt.subplots(2, len(KINDS), figsize=(5 * len(KINDS), 6), sharex=True,
                             gridspec_kw={"height_ratios": [3, 1]}, squeeze=False)
    for j, kind in enumerate(KINDS):
        cal = ev[kind]["calibration"]
        bins = cal["bins"]
        ax, hist = axes[0][j], axes[1][j]
        ax.plot([0, 1], [0, 1], color="0.6", ls="--", lw=1, label="calibrated")
        centres = [(b[0] + b[1]) / 2 for b in bins]
        ax.bar(centres, [b[4] for b in bins], width=0.09, color="tab:blue", alpha=0.7,
               label="accuracy of the argmax")
        ax.plot([b[3] for b in bins], [b[4] for b in bins], "o", color="tab:red",
                label="(mean probability, accuracy)")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.02)
        ax.set_ylabel("accuracy")
        ax.set_title(f"{kind} evidence: ECE {cal['ece']}, n {ev[kind]['n']}")
        ax.legend(loc="upper left", fontsize=8)
        hist.bar(centres, [b[2] for b in bins], width=0.09, color="0.5")
        hist.set_yscale("log")
        hist.set_xlabel("top posterior probability")
        hist.set_ylabel("rows")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bvr-calibration", description=__doc__.splitlines()[0])
    ap.add_argument("metadata", nargs="?", default=model_path("tactics.json"),
                    help="the network's .json (bvr-train-tactics output)")
    ap.add_argument("--out", default="reliability.png", help="PNG to write")
    args = ap.parse_args(argv)
    try:
        meta = json.loads(Path(args.metadata).read_text(encoding="utf-8"))
        ev = meta["evaluation"]
        for kind in KINDS:
            ev[kind]["calibration"]["bins"]
    except (OSError, ValueError) as exc:
        print(f"bvr-calibration: cannot read {args.metadata}: {exc}", file=sys.stderr)
        return 2
    except (KeyError, TypeError):
        print(f"bvr-calibration: {args.metadata} has no calibration (fit it with this version "
              "of bvr-train-tactics)", file=sys.stderr)
        return 2
    labeller = meta.get("dataset", {}).get("labeller", "?")
    path = plot_reliability(meta, args.out, f"{args.metadata}: held-out rows, labels by "
                                            f"{labeller}")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
