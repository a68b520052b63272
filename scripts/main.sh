#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: install dependencies, build,
# export the default policy (the authors' layout at 84x84), check parity
# against PyTorch, print the benchmark table with the PyTorch ratio.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
out="${HYDRA_OUT:-out}"
mkdir -p "$out"
/usr/bin/python3 -m exporter.export --preset authors_84 --seed 0 \
  --out "$out/authors_84.hblob" --reference "$out/authors_84.href"
build/hydra-rt check "$out/authors_84.hblob" "$out/authors_84.href"
/usr/bin/python3 bench/compare.py "$out/authors_84.hblob" "$out/authors_84.href"
