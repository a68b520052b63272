#!/usr/bin/env bash
# Installs every Debian package hydra-rt builds, tests and benchmarks with.
set -euo pipefail
packages=(
  build-essential cmake pkg-config clang-format
  libeigen3-dev libopencv-dev libfcl-dev libccd-dev libgtest-dev libgmock-dev libbenchmark-dev
  libdnnl-dev libxnnpack-dev libpthreadpool-dev
  python3 python3-torch python3-torchvision python3-numpy python3-h5py python3-pytest python3-onnx
  libopenblas0-pthread locales
  clang libclang-rt-14-dev
  libcli11-dev pybind11-dev python3-dev python3-matplotlib zlib1g-dev dpkg-dev
  libmujoco-dev
)
bash "$(dirname "$0")/apt_install.sh" "${packages[@]}"
sudo_cmd=""
[ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
# A comma-decimal locale, for the JSON reader's locale test (tests/cpp/json_test.cc).
if ! locale -a 2>/dev/null | grep -qix 'de_DE\.utf-\?8'; then
  $sudo_cmd sed -i 's/^# *\(de_DE\.UTF-8 UTF-8\)/\1/' /etc/locale.gen
  $sudo_cmd locale-gen
fi
# The ONNX Runtime benchmark peer (Node.js + onnxruntime-node) and its tests.
bash "$(dirname "$0")/../bench/ort/setup.sh"
