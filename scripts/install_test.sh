#!/usr/bin/env bash
# Installs hydra-rt into temporary prefixes and builds an out-of-tree consumer
# (tests/consumer) against each, with find_package(hydra_rt) and with
# pkg-config, then runs it on a fixture blob:
#   1. the static libraries of ${HYDRA_BUILD_DIR:-build} (already built; ctest made the fixtures);
#   2. a BUILD_SHARED_LIBS build, whose libraries must export the public API only,
#      and a C program (tests/consumer/consumer_c.c) on its C API.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
build="${HYDRA_BUILD_DIR:-build}"
case "$build" in /*) ;; *) build="$root/$build" ;; esac
blob="$build/fixtures/small_two_camera.hblob"
scene="$root/tests/fuzz/seeds/scene.json"
[ -f "$blob" ] || { echo "install_test: $blob is missing (run ctest first)" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

consume() {  # prefix label
  local prefix="$1" label="$2"
  cmake -S tests/consumer -B "$work/consumer-$label" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
  cmake --build "$work/consumer-$label" >/dev/null
  "$work/consumer-$label/consumer" "$blob" "$scene"
  local pc_dir
  pc_dir="$(dirname "$(find "$prefix" -name hydra_rt.pc)")"
  # shellcheck disable=SC2046
  c++ -std=c++17 tests/consumer/consumer.cc -o "$work/consumer-$label-pc" \
    $(PKG_CONFIG_PATH="$pc_dir" pkg-config --cflags --libs --static hydra_rt) \
    -Wl,-rpath,"$(PKG_CONFIG_PATH="$pc_dir" pkg-config --variable=libdir hydra_rt)"
  "$work/consumer-$label-pc" "$blob" "$scene" >/dev/null
  echo "install_test: $label install: find_package and pkg-config consumers ran"
}

cmake --install "$build" --prefix "$work/static" >/dev/null
consume "$work/static" static

cmake -S . -B "$work/shared-build" -DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=ON \
  -DHYDRA_BUILD_TESTS=OFF -DHYDRA_BUILD_BENCH=OFF "${launcher[@]}" >/dev/null
cmake --build "$work/shared-build" -j"$(nproc)" >/dev/null
cmake --install "$work/shared-build" --prefix "$work/shared" >/dev/null
lib="$(find "$work/shared" -name 'libhydra_rt.so' | head -1)"
exported="$(nm -D --defined-only "$lib" | c++filt)"
for want in 'hydra::Policy::Load' 'hydra::Policy::Step' 'hydra::InputMap::SetImage' 'hydra::Blob::Open'; do
  grep -qF "$want" <<<"$exported" || { echo "install_test: $lib does not export $want" >&2; exit 1; }
done
leaked="$(grep -E 'hydra::(fast|ref|json)::|hydra::(BuildProgram|PlanArena|WorkerPool|ChooseEvaluator|PreprocessFrame|Crc32)' <<<"$exported" || true)"
if [ -n "$leaked" ]; then
  echo "install_test: $lib exports internals:" >&2
  echo "$leaked" | head -20 >&2
  exit 1
fi
echo "install_test: libhydra_rt.so exports $(grep -c 'hydra::' <<<"$exported") hydra:: symbols, no internals"
consume "$work/shared" shared
# A C program on the C API: with shared libraries the C compiler links it.
cc -std=c11 tests/consumer/consumer_c.c -o "$work/consumer-c" \
  $(PKG_CONFIG_PATH="$(dirname "$(find "$work/shared" -name hydra_rt.pc)")" pkg-config --cflags --libs hydra_rt) \
  -lm -Wl,-rpath,"$(dirname "$lib")"
"$work/consumer-c" "$blob"
"$work/shared/bin/hydra-rt" inspect "$blob" >/dev/null
echo "install_test: ok"
