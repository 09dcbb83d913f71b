"""Training curves of several runs side by side (paper Fig. 8), from their ``progress.csv``.

    python -m bvr_nodes.analysis.curves runs/php_row__seed1 runs/ppo__seed1 ... -o curves.png
"""

from __future__ import annotations

import argparse
import csv
import os
import sys

import numpy as np

PANELS = (("ep_return", "episode return"), ("php_hits_per_episode", "PHP hits per episode"),
          ("ep_length", "episode length (steps)"), ("crash_rate", "crashes per episode"))


def read_progress(run_dir: str) -> dict[str, np.ndarray]:
    """Columns of ``<run_dir>/progress.csv`` as float arrays."""
    with open(os.path.join(run_dir, "progress.csv"), encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{run_dir}/progress.csv has no rows")
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def _smooth(y: np.ndarray, n: int = 10) -> np.ndarray:
    ok = np.where(np.isfinite(y), y, np.nan)
    out = np.empty_like(ok)
    for i in range(len(ok)):
        w = ok[max(0, i - n + 1):i + 1]
        out[i] = np.nanmean(w) if np.isfinite(w).any() else np.nan
    return out


def plot_runs(run_dirs: list[str], out_png: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    for run in run_dirs:
        data = read_progress(run)
        label = os.path.basename(os.path.normpath(run))
        for ax, (key, title) in zip(axes.flat, PANELS):
            ax.plot(data["global_step"] / 1e6, _smooth(data[key]), lw=1.2, label=label)
            ax.set(title=title, xlabel="env steps (M)")
    axes.flat[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs", nargs="+")
    p.add_argument("-o", "--out", default="out/curves.png")
    a = p.parse_args(argv)
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    plot_runs(a.runs, a.out)
    print(a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
