"""Table and curves of the PHP/ROW ablation (experiments/ablation.sh writes the runs it reads).

    .venv/bin/python experiments/ablation_report.py runs/ablation

Writes ``<dir>/table.md`` (mean ± standard deviation over seeds, beside the paper's figures)
``<dir>/curves.png`` (Fig 8: episode return and PHP hits per episode against env steps,
mean over seeds with the min–max band) and ``<dir>/fig11.png`` (Fig 11: the normalised heading
error of 90° level turns against steps, ``training.evaluate.level_turns``, mean over seeds).
"""

from __future__ import annotations

import csv
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

#: Run groups: (label, run-name prefix) — a run is named <variant>__<recipe|paper>__s<seed>.
GROUPS = (("PHP-ROW (PHP, ROW ~ U[0,1])", "php_row__recipe"),
          ("no PHP, ROW ~ U[0,1]", "no_php__recipe"),
          ("PHP, ROW ≡ 1 (full roll restriction)", "full_roll__recipe"),
          ("PHP, ROW ≡ 0 (no roll restriction)", "no_roll__recipe"),
          ("PHP-ROW, the paper's reward as printed", "php_row__paper"))
#: (column, evaluation key, format)
COLUMNS = (("success", "success_rate", "{:.3f}"), ("crash", "crash_rate", "{:.3f}"),
           ("90° settle (steps)", "settle_90deg_steps", "{:.1f}"),
           ("altitude error (m)", "altitude_error_m", "{:.0f}"),
           ("speed error (m/s)", "speed_error_mps", "{:.1f}"),
           ("Table 4: rolls in level flight", "rolls_level_flight", "{:.2f}"),
           ("Table 4: roll in turns (rad)", "roll_high_curvature_rad", "{:.3f}"))
PAPER = {"PHP-ROW (PHP, ROW ~ U[0,1])": "0 rolls, 1.521 rad; settle ~40",
         "PHP, ROW ≡ 1 (full roll restriction)": "0 rolls, 1.813 rad",
         "PHP, ROW ≡ 0 (no roll restriction)": "92 rolls, 0.282 rad",
         "no PHP, ROW ~ U[0,1]": "(not in the paper)",
         "PHP-ROW, the paper's reward as printed": "-"}


def _cell(values: list[float], fmt: str) -> str:
    vals = [v for v in values if v is not None]
    if not vals:
        return "never"
    if len(vals) == 1:
        return fmt.format(vals[0])
    return f"{fmt.format(np.mean(vals))} ± {fmt.format(np.std(vals, ddof=1))}"


def main(root: str) -> int:
    root_p = Path(root)
    evals = {p.stem: next(iter(json.loads(p.read_text()).values()))
             for p in sorted((root_p / "eval").glob("*.json"))}
    lines = ["| model | seeds | " + " | ".join(c for c, _, _ in COLUMNS)
             + " | Fig 11: 90° level turn settle (steps) | Experiment 1 (ROW .5): steps, mean"
             " alt. error (m) | paper |",
             "|" + " --- |" * (len(COLUMNS) + 5)]
    fig11: dict[str, list[np.ndarray]] = defaultdict(list)
    curves: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = defaultdict(list)
    for label, prefix in GROUPS:
        runs = sorted(k for k in evals if k.startswith(prefix + "__s"))
        if not runs:
            continue
        cells = [_cell([evals[r].get(key) for r in runs], fmt) for _, key, fmt in COLUMNS]
        e1 = [evals[r].get("flight_checks", {}).get("experiment1", {}).get("row_0.5", {})
              for r in runs]
        turns = [evals[r].get("flight_checks", {}).get("level_turns", {}) for r in runs]
        turn_cell = _cell([t.get("settle_steps_mean") for t in turns], "{:.1f}")
        fig11[label] = [np.array(t["normalized_error"]) for t in turns if "normalized_error" in t]
        e1_cell = ", ".join(f"{e.get('steps', '?')} / {e.get('mean_altitude_error_m', 0):.0f}"
                            for e in e1)
        lines.append(f"| {label} | {len(runs)} | " + " | ".join(cells)
                     + f" | {turn_cell} | {e1_cell} | {PAPER[label]} |")
        for r in runs:
            with open(root_p / "runs" / r / "progress.csv", encoding="utf-8") as fh:
                rows = list(csv.DictReader(fh))
            curves[label].append((np.array([float(x["global_step"]) for x in rows]),
                                  np.array([float(x["ep_return"]) for x in rows]),
                                  np.array([float(x["php_hits_per_episode"]) for x in rows])))
    (root_p / "table.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for label, runs in curves.items():
        n = min(len(s) for s, _, _ in runs)
        steps = runs[0][0][:n] / 1e6
        for ax, k in ((axes[0], 1), (axes[1], 2)):
            y = np.stack([r[k][:n] for r in runs])
            y = np.where(np.isfinite(y), y, np.nan)
            ax.plot(steps, np.nanmean(y, axis=0), lw=1.2, label=f"{label} ({len(runs)})")
            if len(runs) > 1:
                ax.fill_between(steps, np.nanmin(y, axis=0), np.nanmax(y, axis=0), alpha=0.2)
    axes[0].set(xlabel="env steps (M)", ylabel="episode return", title="Fig 8: return")
    axes[1].set(xlabel="env steps (M)", ylabel="PHP hits per episode", title="PHP hits")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(root_p / "curves.png", dpi=110)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for label, traces in fig11.items():
        if traces:
            y = np.stack(traces)
            ax.plot(np.arange(1, y.shape[1] + 1), y.mean(axis=0), lw=1.2, label=label)
            if len(traces) > 1:
                ax.fill_between(np.arange(1, y.shape[1] + 1), y.min(axis=0), y.max(axis=0),
                                alpha=0.2)
    ax.axhline(0.1, color="grey", lw=0.8, ls="--")
    ax.axvline(40, color="grey", lw=0.8, ls=":")
    ax.set(xlabel="step (0.2 s)", ylabel="|Δψ(t)| / |Δψ(0)|", ylim=(0, 1.2),
           title="Fig 11: 90° level turns, 20,000 ft, 300 m/s (paper: settled in ~40 steps)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(root_p / "fig11.png", dpi=110)
    print((root_p / "table.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "runs/ablation"))
