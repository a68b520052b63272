#!/usr/bin/env bash
# The ctest suite under sanitizers, each build in its own directory:
#   ASan + UBSan (${HYDRA_ASAN_BUILD_DIR:-build-asan}): every test;
#   TSan (${HYDRA_TSAN_BUILD_DIR:-build-tsan}): every threaded test (the
#   worker pool, and the policy tests that step with 2 or more threads).
# Any report fails the run: UBSan does not recover, ASan, LSan and TSan stop
# at the first error. The malloc-counting test counts through the
# sanitizer's allocation hook in these builds (runtime/util/alloc_counter.cc).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="$(nproc)"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

# configure_and_build DIR FLAGS [TARGET...]
configure_and_build() {
  local dir="$1" flags="$2"
  shift 2
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo "${launcher[@]}" \
    -DCMAKE_CXX_FLAGS="$flags -fno-omit-frame-pointer" -DCMAKE_C_FLAGS="$flags -fno-omit-frame-pointer" \
    -DCMAKE_EXE_LINKER_FLAGS="$flags"
  local targets=()
  for t in "$@"; do targets+=(--target "$t"); done
  cmake --build "$dir" -j"$jobs" "${targets[@]}"
}

asan="${HYDRA_ASAN_BUILD_DIR:-build-asan}"
configure_and_build "$asan" "-fsanitize=address,undefined -fno-sanitize-recover=undefined"
(
  cd "$asan"
  ASAN_OPTIONS=abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --output-on-failure -j"$jobs"
)

# TSan: the worker pool and parallel kernel tests, the locked + pinned
# 2-thread policy, and the policy tests that step with 1-3 threads on low_dim
# and on small_two_camera in each dtype (f32, f16, int8; not _mixed). The small_gmm fixtures run the same parallel kernels (per-camera
# trunks instead of a shared one); under TSan they would double the ~5 min.
tsan="${HYDRA_TSAN_BUILD_DIR:-build-tsan}"
configure_and_build "$tsan" "-fsanitize=thread" worker_pool_test policy_test
threaded_policy='Fixtures/PolicyFixtures\.(OutputsAreBitwiseIdenticalForAnyThreadCount|StepAllocatesNothingOver100Ticks)/"(low_dim|small_two_camera(_f16|_int8)?)"'
(
  cd "$tsan"
  TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1 \
    ctest --output-on-failure -j"$jobs" -R "^((WorkerPool|ParallelKernels|PolicyOptions)\\.|$threaded_policy)"
)
