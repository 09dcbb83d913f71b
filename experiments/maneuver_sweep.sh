#!/usr/bin/env bash
# How the AI's maneuver parameters (config/tactics_ai.yaml) were chosen, by outcome
# against the training opponents only (expert, aggressive), never the held-out doctrines.
#   stage 1: 12 candidates, 40 rounds per opponent, geometry seeds 500-519, keep-in off
#   stage 2: 5 finalists, 100 rounds per opponent, seeds 600-649; suffix -k: keep-in on
# Criterion (fixed before stage 2): the largest min(W - L) over the two opponents, then the
# largest mean. Usage: experiments/maneuver_sweep.sh [out dir, default runs/maneuver_sweep]
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/maneuver_sweep}"
mkdir -p "$out/configs"
high="climbing_expansion: {altitude_m: 10000.0, speed_mps: 320.0, row: 0.5}"
cruise8="directional_attack: {altitude_m: 8000.0, speed_mps: 300.0, row: 0.8}
s_maneuver: {altitude_m: 8000.0, speed_mps: 300.0, row: 0.3}
offset_guidance: {altitude_m: 8000.0, speed_mps: 300.0, row: 0.8}"
beam="escape_offset_rad: 1.5707"
w() { printf '%s\n' "${@:2}" > "$out/configs/$1.yaml"; }
w A "{}"
w B "$high"
w C "$high" "offset_angle_rad: 0.87"
w D "$high" "$cruise8"
w E "$high" "$cruise8" "offset_angle_rad: 0.87" \
  "tail_escape: {altitude_m: 6000.0, speed_mps: 340.0, row: 0.0}"
w F "fire_zone: 0.5"
w G "fire_zone: 0.25"
w DF "$high" "$cruise8" "fire_zone: 0.5"
w DG "$high" "$cruise8" "fire_zone: 0.25"
w DN "$high" "$cruise8" "$beam"
w FN "fire_zone: 0.5" "$beam"
w GN "fire_zone: 0.25" "$beam"
# The expert's network (the shipped tables' dataset: bvr-make-dataset as in docs/tactics.md,
# out/tactics_dataset) without and with the keep-in, no maneuver parameters in the metadata.
# The recorded tables were flown on an expert network fitted on a dataset flown by another
# actor (97 % of its 1,728 configurations have the same argmax), so figures differ a little.
for k in plain k; do
  [ -f "$out/net_$k/tactics.npz" ] && continue
  flag=--no-keep-in-area; [ "$k" = k ] && flag=--keep-in-area
  .venv/bin/bvr-train-tactics --dataset out/tactics_dataset --disengage-when-empty $flag \
    --out "$out/net_$k/tactics" > "$out/net_$k.log"
done
play() {  # name rounds seed network
  [ -f "$out/$1_$2/table.md" ] && return
  .venv/bin/bvr-tournament --focus bayes --seats bayes,expert,aggressive --rounds "$2" \
    --seed "$3" --disengage-when-empty --network "$4" --maneuver-config "$out/configs/${1%-k}.yaml" \
    --acmi 0 --no-progress --out "$out/$1_$2" > /dev/null
  echo "$1 ($2 rounds per opponent): $out/$1_$2/table.md"
}
for c in A B C D E F G DF DG DN FN GN; do
  play "$c" 40 500 "$out/net_plain/tactics.bif"
done
for c in A A-k G-k F-k DF-k; do
  net="$out/net_plain/tactics.bif"; [ "$c" != "${c%-k}" ] && net="$out/net_k/tactics.bif"
  play "$c" 100 600 "$net"
done
# Which part does what, on Experiment 2's seeds (0-49) and all four opponents: the keep-in
# alone, the held shot alone (the recorded tables were flown on that other expert network's
# tables, its .json edited for the keep-in).
for part in keepin_only:net_k:A firezone_only:net_plain:G; do
  IFS=: read -r name net cfg <<< "$part"
  [ -f "$out/$name/table.md" ] && continue
  .venv/bin/bvr-tournament --focus bayes --rounds 100 --disengage-when-empty --acmi 0 \
    --no-progress --network "$out/$net/tactics.bif" --maneuver-config "$out/configs/$cfg.yaml" \
    --out "$out/$name" > /dev/null
  echo "$name: $out/$name/table.md"
done
# Stage 3: on the shipped actor and network, the
# search's memory of the last track (search_memory_s) and the S maneuver's amplitude, all with
# the held shot; training opponents only, 100 rounds per opponent on seeds 600-649, the two
# best confirmed on seeds 700-749. Same criterion as stage 2.
w8() { printf 'fire_zone: 0.25\n%s\n' "${@:2}" > "$out/configs/$1.yaml"; }
w8 s8_m0
w8 s8_m15 "search_memory_s: 15"
w8 s8_m40 "search_memory_s: 40"
w8 s8_a30m0 "s_amplitude_rad: 0.5236"
w8 s8_a30m15 "s_amplitude_rad: 0.5236" "search_memory_s: 15"
w8 s8_a20m0 "s_amplitude_rad: 0.35"
w8 s8_a20m15 "s_amplitude_rad: 0.35" "search_memory_s: 15"
w8 s8_a10m15 "s_amplitude_rad: 0.1745" "search_memory_s: 15"
play8() {  # name seed
  [ -f "$out/$1_$2/table.md" ] && return
  .venv/bin/bvr-tournament --focus bayes --seats bayes,expert,aggressive --rounds 100 \
    --seed "$2" --disengage-when-empty --maneuver-config "$out/configs/$1.yaml" \
    --acmi 0 --no-progress --out "$out/$1_$2" > /dev/null
  echo "$1 (seed $2): $out/$1_$2/table.md"
}
for c in s8_m0 s8_m15 s8_m40 s8_a30m0 s8_a30m15 s8_a20m0 s8_a20m15 s8_a10m15; do play8 "$c" 600; done
for c in s8_m0 s8_a20m15 s8_a20m0; do play8 "$c" 700; done
