// acc += dot4(u8, s8) per int32 lane (vpdpbusd) as inline asm: GCC 12's
// intrinsic copies every accumulator through a spare register (and spills
// in 6x2 tiles), which costs the GEMM a third of its rate.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include <cstdint>

namespace hydra::fast {

__attribute__((target("avx512f,avx512vnni"), always_inline)) inline void DotU8S8(__m512i& acc,
                                                                                 __m512i u8,
                                                                                 const void* s8) {
  __asm__("vpdpbusd %2, %1, %0" : "+v"(acc) : "v"(u8), "m"(*static_cast<const __m512i*>(s8)));
}

// The s8 operand is one 4-byte group broadcast to every lane.
__attribute__((target("avx512f,avx512vnni"), always_inline)) inline void DotU8S8Broadcast(
    __m512i& acc, __m512i u8, const void* s8x4) {
  __asm__("vpdpbusd %2%{1to16%}, %1, %0"
          : "+v"(acc)
          : "v"(u8), "m"(*static_cast<const int32_t*>(s8x4)));
}

}  // namespace hydra::fast
#endif
