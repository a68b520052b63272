#!/usr/bin/env bash
# usage: scripts/fuzz.sh [SECONDS_PER_TARGET]   (default 30)
# Builds the libFuzzer targets in tests/fuzz with Debian's clang (ASan + UBSan)
# into ${HYDRA_FUZZ_BUILD_DIR:-build-fuzz} and runs each for SECONDS from a seed
# corpus of real exports: the ctest fixtures in ${HYDRA_BUILD_DIR:-build}/fixtures
# (made there if missing), configs, a scene and np.savez / hydra-rt npz files.
# Any crash, hang (> 10 s on one input), leak or UB report fails the run; the
# last lines give executions and coverage per target.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-30}"
build="${HYDRA_FUZZ_BUILD_DIR:-build-fuzz}"
fixtures="${HYDRA_BUILD_DIR:-build}/fixtures"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
targets=(blob_fuzzer reference_fuzzer scene_fuzzer json_fuzzer npz_fuzzer)

cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DHYDRA_FUZZ=ON -DHYDRA_WERROR=OFF -DHYDRA_BUILD_TESTS=OFF "${launcher[@]}"
build_args=()
for t in "${targets[@]}"; do build_args+=(--target "$t"); done
cmake --build "$build" -j"$(nproc)" "${build_args[@]}"

[ -f "$fixtures/tiny.hblob" ] || /usr/bin/python3 tests/make_fixtures.py "$fixtures"
seeds="$build/seeds"
rm -rf "$seeds"
mkdir -p "$seeds"/{blob_fuzzer,reference_fuzzer,scene_fuzzer,json_fuzzer,npz_fuzzer}
cp "$fixtures"/tiny.hblob "$fixtures"/tiny.href "$seeds/blob_fuzzer/"
cp "$fixtures"/tiny.href "$seeds/reference_fuzzer/"
cp tests/fuzz/seeds/scene.json "$seeds/scene_fuzzer/"
cp tests/fuzz/seeds/scene.json tests/fixtures/*.json "$seeds/json_fuzzer/"
/usr/bin/python3 - "$seeds/npz_fuzzer" <<'PY'
import sys
import numpy as np
out = sys.argv[1]
rng = np.random.default_rng(0)
np.savez(f"{out}/episode.npz", **{"obs/ee_position": rng.normal(size=(4, 3)).astype(np.float32),
                                  "obs/image": rng.integers(0, 255, (4, 8, 8, 3), dtype=np.uint8)})
np.savez(f"{out}/f8.npz", a=np.arange(6, dtype=np.float64).reshape(2, 3))
PY
# hydra-rt run's own output (io/npz.cc WriteNpz), when the main build has it.
if [ -x "${HYDRA_BUILD_DIR:-build}/hydra-rt" ]; then
  /usr/bin/python3 - "$build/episode.npz" <<'PY'
import sys
import numpy as np
np.savez(sys.argv[1], **{"obs/ee_position": np.zeros((3, 3), np.float32),
                         "obs/gripper_pos": np.zeros((3, 1), np.float32)})
PY
  "${HYDRA_BUILD_DIR:-build}/hydra-rt" run "$fixtures/tiny.hblob" --observations "$build/episode.npz" \
    --out "$seeds/npz_fuzzer/outputs.npz" >/dev/null
fi

summary=()
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  mkdir -p "$corpus"
  log="$build/$t.log"
  echo "== $t: $seconds s"
  if ! "$build/tests/fuzz/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$build/$t-" "$corpus" "$seeds/$t" >"$log" 2>&1; then
    tail -n 60 "$log"
    echo "fuzz.sh: $t failed; the input is $build/$t-*"
    exit 1
  fi
  runs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$')"
  cov="$(grep -E '^#[0-9]+.*(DONE|pulse|NEW|REDUCE)' "$log" | tail -n 1 | grep -o 'cov: [0-9]*' || true)"
  summary+=("$(printf '%-18s %10s executions in %s s, %s, corpus %s files' \
    "$t" "$runs" "$seconds" "${cov:-cov: ?}" "$(ls "$corpus" | wc -l)")")
done
printf '%s\n' "${summary[@]}"
