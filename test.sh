#!/usr/bin/env bash
# Set up and run the whole test suite (lint + pytest). CI calls exactly this.
# Extra arguments go to pytest: ./test.sh -m "not slow" is the quick loop (CONTRIBUTING.md).
set -euo pipefail
cd "$(dirname "$0")"
scripts/setup_venv.sh requirements-test.txt
.venv/bin/ruff check .   # every Python file of the repository (pyproject.toml: rules, excludes)
# Each test has its own limit (pytest-timeout, pyproject.toml); this one bounds the whole run
# (the full suite takes ~10 min on 2 cores), so that nothing can hold CI until its own limit.
exec timeout --kill-after=60 "${BVR_TEST_TIMEOUT_S:-2400}" .venv/bin/python -m pytest -q "$@"
