#!/usr/bin/env bash
# Debian packages of hydra-rt: bash scripts/package.sh OUT
# Configures and builds a shared-library Release build (in $HYDRA_PACKAGE_BUILD,
# default OUT/build; an existing one is reused) and runs CPack there, writing
# into OUT: libhydra-rt<major>, libhydra-rt-dev, hydra-rt-tools and
# python3-hydra-rt (.deb, cmake/hydra_package.cmake). Install them with
# `apt-get install ./OUT/*.deb`.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -eq 1 ] || { echo "usage: bash scripts/package.sh OUT" >&2; exit 2; }
out="$1"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
build="${HYDRA_PACKAGE_BUILD:-$out/build}"
# dpkg-shlibdeps (dpkg-dev) computes the packages' library dependencies.
bash scripts/apt_install.sh dpkg-dev >/dev/null
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=ON \
  -DHYDRA_BUILD_TESTS=OFF -DHYDRA_BUILD_BENCH=OFF "${launcher[@]}" >/dev/null
cmake --build "$build" -j"$(nproc)" >/dev/null
(cd "$build" && cpack -G DEB -B "$out" >/dev/null)
rm -rf "$out/_CPack_Packages"
for deb in "$out"/*.deb; do
  echo "package: $(basename "$deb"): $(dpkg-deb -f "$deb" Depends)"
done
