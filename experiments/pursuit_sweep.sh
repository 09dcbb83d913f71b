#!/usr/bin/env bash
# How pursuit_margin_mps (config/tactics_ai.yaml) was chosen, by outcome against
# the training opponents only (expert, aggressive), never the held-out doctrines.
#   probe: the AI without the margin (base), the S maneuver simply faster (320, 340 m/s) and the margin (20, 40 m/s),
#          50 rounds against expert on seeds 600-624
#   stage 2: margins 20, 40, 60 m/s, 100 rounds per opponent on seeds 600-649
#   confirmation: the chosen margin on seeds 700-749
# Criterion (experiments/maneuver_sweep.sh's, fixed before stage 2): the largest min(W - L) over the two opponents,
# then the largest mean. Every candidate keeps the shipped fire_zone, weave and memory.
# The recorded tables were flown with network tables fitted before the margin was shipped;
# a rerun flies the shipped tables, which differ in 56 rarely visited configurations (on seeds
# 700-749 the shipped tables score 98/2/0 against aggressive where those scored 95/3/2; base
# at seeds 600-624 is the same 28/21/1).
# Usage: experiments/pursuit_sweep.sh [out dir, default runs/pursuit_sweep] [margin to confirm, 60]
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/pursuit_sweep}"
confirm="${2:-60}"
mkdir -p "$out/configs"
ai="fire_zone: 0.25
s_amplitude_rad: 0.35
search_memory_s: 15"
printf '%s\n' "$ai" > "$out/configs/base.yaml"  # the AI without the margin
for v in 320 340; do
  printf '%s\ns_maneuver: {altitude_m: 6000.0, speed_mps: %s.0, row: 0.3}\n' "$ai" "$v" \
    > "$out/configs/s$v.yaml"
done
for v in 20 40 60; do printf '%s\npursuit_margin_mps: %s.0\n' "$ai" "$v" > "$out/configs/p$v.yaml"; done
t() {  # name seeds seed rounds
  [ -f "$out/$1_$3_$4/table.md" ] || .venv/bin/bvr-tournament --focus bayes --seats "$2" \
    --rounds "$4" --seed "$3" --disengage-when-empty --maneuver-config "$out/configs/$1.yaml" \
    --acmi 0 --no-progress --out "$out/$1_$3_$4" > /dev/null
  echo "$1 seeds $3 ($4 rounds): $(grep -E '^\| bayes vs (expert|aggressive) \| bayes' "$out/$1_$3_$4/table.md" \
    | awk -F'|' '{printf "%s %s %s  ", $2, $5, $6}')"
}
for c in base s320 s340 p20 p40; do t "$c" bayes,expert 600 50; done
for c in p20 p40 p60; do t "$c" bayes,expert,aggressive 600 100; done
t "p$confirm" bayes,expert,aggressive 700 100
