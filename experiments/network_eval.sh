#!/usr/bin/env bash
# A candidate tactics network judged as the maneuver parameters were (experiments/maneuver_sweep.sh):
#   stage train:    training opponents only (expert, aggressive), 100 rounds each on seeds
#                   600-649, then 700-749 (the choice is made on these, by min W - L);
#   stage heldout:  Experiment 2 (all four opponents, 100 rounds each) on seeds 0-49 and 50-99.
# Usage: experiments/network_eval.sh NETWORK.bif OUT [train|heldout|all]
set -euo pipefail
cd "$(dirname "$0")/.."
net="$1"
out="$2"
stage="${3:-all}"
mkdir -p "$out"
t() {  # name seed seats
  [ -f "$out/$1/table.md" ] && return
  .venv/bin/bvr-tournament --focus bayes --seats "$3" --rounds 100 --seed "$2" \
    --disengage-when-empty --network "$net" --acmi 0 --no-progress --out "$out/$1" > /dev/null
}
if [ "$stage" != heldout ]; then
  t train_600 600 bayes,expert,aggressive
  t train_700 700 bayes,expert,aggressive
fi
if [ "$stage" != train ]; then
  t seeds0 0 bayes,expert,aggressive,disciplined,defensive
  t seeds50 50 bayes,expert,aggressive,disciplined,defensive
fi
for r in "$out"/*/table.md; do
  echo "$(basename "$(dirname "$r")"): $(grep -E '^\| bayes vs [a-z]+ \| bayes' "$r" \
    | awk -F'|' '{printf "%s %s %s L/round %s;", $2, $5, $6, $9}')"
done
