#!/usr/bin/env bash
# Configures and builds hydra-rt (Release) into ${HYDRA_BUILD_DIR:-build}.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${HYDRA_BUILD_DIR:-build}"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j"$(nproc)"
