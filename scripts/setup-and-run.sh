#!/usr/bin/env bash
# README command 1: install dependencies, build, run the main job on the default scenario.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh calmride  # the program alone: tests, benchmarks and Python are for the test command
build/calmride run "$@"
