#!/usr/bin/env bash
# Which of a learnt teacher's overrides pays (experiments/README.md)?
# Fits one network per subset of the teacher's overrides on the teacher's own dataset
# (bvr-train-tactics --teacher) and flies each against the training opponents only (expert,
# aggressive; 100 rounds per opponent on seeds 600-649), never the held-out doctrines.
#   none: the teacher's dataset with the expert's labels (the control: same rows, no override)
#   k1..kN: one override each; all: the whole teacher
# Usage: experiments/teacher_keys.sh TEACHER_RUN [OUT] [SEED]
#   TEACHER_RUN: an experiments.teachers.improve_tactics --out folder (teacher.json, dataset/)
#   extra subsets: SUBSETS="k1+k3 k1+k2+k3" experiments/teacher_keys.sh ...
set -euo pipefail
cd "$(dirname "$0")/.."
run="$1"
out="${2:-runs/teacher_keys}"
seed="${3:-600}"
mkdir -p "$out/teachers"
py=.venv/bin/python
# One teacher file per subset: none, k1..kN, all, and the SUBSETS given.
$py - "$run/teacher.json" "$out/teachers" ${SUBSETS:-} <<'EOF'
import json, sys
from pathlib import Path
doc = json.loads(Path(sys.argv[1]).read_text())
keys = sorted(doc["overrides"])
out = Path(sys.argv[2])
subsets = {"none": [], "all": keys, **{f"k{i + 1}": [k] for i, k in enumerate(keys)}}
for name in sys.argv[3:]:
    subsets[name] = [keys[int(p[1:]) - 1] for p in name.split("+")]
for name, ks in subsets.items():
    (out / f"{name}.json").write_text(json.dumps(
        {**doc, "overrides": {k: doc["overrides"][k] for k in ks}}, indent=1) + "\n")
print("\n".join(f"k{i + 1}: {k} -> {doc['overrides'][k]}" for i, k in enumerate(keys)))
EOF
for t in "$out"/teachers/*.json; do
  name=$(basename "$t" .json)
  net="$out/net_$name/tactics"
  [ -f "$net.npz" ] || .venv/bin/bvr-train-tactics --dataset "$run/dataset" --teacher "$t" \
    --out "$net" > "$out/net_$name.log"
  res="$out/${name}_$seed"
  [ -f "$res/table.md" ] || .venv/bin/bvr-tournament --focus bayes --seats bayes,expert,aggressive \
    --rounds 100 --seed "$seed" --disengage-when-empty --network "$net.bif" --acmi 0 \
    --no-progress --out "$res" > /dev/null
  echo "$name: $(grep -E '^\| bayes vs (expert|aggressive) \| bayes' "$res/table.md" \
    | awk -F'|' '{printf "%s %s  ", $2, $6}')"
done
