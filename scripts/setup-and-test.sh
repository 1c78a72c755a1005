#!/usr/bin/env bash
# README command 2: install dependencies, build, run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/check-format.sh
scripts/build.sh
ctest --test-dir build --output-on-failure -j2
# The Python module's suite, with Debian's interpreter (the one numpy and pytest belong to).
PYTHONPATH=build/python /usr/bin/python3 -m pytest -q python/tests
