#!/usr/bin/env bash
# The PHP/ROW ablation (issue 10): every variant from scratch at one recipe and one budget,
# then bvr-eval-actor on each and the table + curves (experiments/ablation_report.py).
# Usage: experiments/ablation.sh [steps per run, default 300000] [out dir, default runs/ablation]   (resumable: finished runs skip;
# start it twice to train two runs at a time: a run is taken by the first to lock it)
set -euo pipefail
cd "$(dirname "$0")/.."
steps="${1:-300000}"
out="${2:-runs/ablation}"
mkdir -p "$out/runs" "$out/eval"
# The recipe is the shipped actor's phase 1 (scripts/train_shipped_actor.sh), the one that
# learns turns from scratch: Table 2 PPO, heading potential shaping 300, a curriculum that
# reaches full difficulty at 800 k steps, the paper's fixed targets. (The later phases' recipe from scratch, with the altitude
# shaping and penalty from step 0, lets no variant learn to turn within 1 M steps.)
common="--total-timesteps $steps --curriculum-frac $(python3 -c "print(round(800000 / $steps, 4))")
  --init-logstd -0.5 --minibatch-size 250 --vector sync --num-envs 2 --anneal-lr
  --normalize-reward --out-dir $out/runs"
recipe="$common --heading-shaping 300"
# The paper's reward and task as printed: no shaping, no penalty, fixed targets only.
paper="$common"
runs=()
for seed in 1 2 3; do
  runs+=("php_row $seed recipe" "no_php $seed recipe")
done
runs+=("full_roll 1 recipe" "no_roll 1 recipe" "php_row 1 paper")
for r in "${runs[@]}"; do
  read -r variant seed kind <<<"$r"
  name="${variant}__${kind}__s${seed}"
  args=$recipe; [ "$kind" = paper ] && args=$paper
  if [ -f "$out/eval/$name.json" ]; then continue; fi
  mkdir "$out/runs/$name.lock" 2>/dev/null || continue  # another stream has it
  if [ ! -f "$out/runs/$name/actor.json" ] || ! grep -q "\"global_step\": $steps" "$out/runs/$name/actor.json"; then
    # shellcheck disable=SC2086
    .venv/bin/bvr-train-actor --variant "$variant" --seed "$seed" $args --run-name "$name"
  fi
  if [ ! -f "$out/eval/$name.json" ]; then
    .venv/bin/bvr-eval-actor "$out/runs/$name/actor.pt" --cases 100 --out "$out/eval/$name"
    cp "$out/eval/$name/evaluation.json" "$out/eval/$name.json"
  fi
  rmdir "$out/runs/$name.lock"
done
.venv/bin/python experiments/ablation_report.py "$out"
