#!/usr/bin/env bash
# The main job: set up, then fly the default scenario and write a result under out/.
set -euo pipefail
cd "$(dirname "$0")"
scripts/setup_venv.sh requirements.txt
exec .venv/bin/bvr-fly "$@"
