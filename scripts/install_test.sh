#!/usr/bin/env bash
# Installs hydra-rt into temporary prefixes and builds an out-of-tree consumer
# (tests/consumer) against each, with find_package(hydra_rt) and with
# pkg-config, then runs it on a fixture blob:
#   1. the static libraries of ${HYDRA_BUILD_DIR:-build} (already built; ctest made the fixtures);
#   2. a BUILD_SHARED_LIBS build, whose libraries must export the public API only,
#      and a C program (tests/consumer/consumer_c.c) on its C API;
#   3. the Debian packages scripts/package.sh makes of that build, unpacked into
#      a temporary root: the consumers, the tool and the Python module.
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

# The shared build is the one scripts/package.sh makes the .debs from.
HYDRA_PACKAGE_BUILD="$work/shared-build" bash scripts/package.sh "$work/debs"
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

# The Debian packages, unpacked into a root of their own: the consumers build
# against -dev, the tool runs, and the Python module imports and loads a blob.
for deb in "$work"/debs/*.deb; do dpkg-deb -x "$deb" "$work/debroot"; done
consume "$work/debroot/usr" deb
LD_LIBRARY_PATH="$work/debroot/usr/lib" "$work/debroot/usr/bin/hydra-rt" inspect "$blob" >/dev/null
PYTHONPATH="$work/debroot/usr/lib/python3/dist-packages" /usr/bin/python3 -c "
import sys, hydra_rt
assert hydra_rt.__file__.startswith('$work/debroot/'), hydra_rt.__file__
p = hydra_rt.Policy(sys.argv[1])
print('install_test: python3-hydra-rt', hydra_rt.__version__, 'loads', sys.argv[1].rsplit('/', 1)[1],
      'with', len(p.metadata['config']['cameras']), 'cameras')" "$blob"
echo "install_test: ok"
