#!/usr/bin/env bash
# Configures and builds the release tree in build/release (warnings as errors).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DRELIEF_WERROR=ON "$@" >/dev/null
cmake --build build/release -j "$(nproc)"
