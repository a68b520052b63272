#!/usr/bin/env bash
# Sets up the ONNX Runtime peer: python3-onnx and Node.js/npm from Debian when
# missing, then onnxruntime-node (pinned by package-lock.json) in bench/ort/node_modules.
set -euo pipefail
cd "$(dirname "$0")"
missing=()
/usr/bin/python3 -c "import onnx" 2>/dev/null || missing+=(python3-onnx)
command -v node >/dev/null || missing+=(nodejs)
command -v npm >/dev/null || missing+=(npm)
[ ${#missing[@]} -eq 0 ] || bash ../../scripts/apt_install.sh "${missing[@]}"
# --ignore-scripts: the package's install script downloads CUDA files from a
# host that is not reachable; the Linux x64 CPU library ships in the package.
npm ls --depth=0 >/dev/null 2>&1 || npm ci --ignore-scripts --no-audit --no-fund
