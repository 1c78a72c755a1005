#!/usr/bin/env bash
# Configures and builds calmride in build/ (Release): everything, or the targets
# given (scripts/build.sh calmride: the program alone). CI=true turns on -Werror.
set -euo pipefail
cd "$(dirname "$0")/.."
werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCALMRIDE_WERROR="$werror" >/dev/null
cmake --build build -j"${CALMRIDE_JOBS:-2}" ${1:+--target "$@"}
