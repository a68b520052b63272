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

// Both operands in registers (an s8 vector used against several u8 ones).
__attribute__((target("avx512f,avx512vnni"), always_inline)) inline void DotU8S8(__m512i& acc,
                                                                                 __m512i u8,
                                                                                 __m512i s8) {
  __asm__("vpdpbusd %2, %1, %0" : "+v"(acc) : "v"(u8), "v"(s8));
}

// The s8 operand is one 4-byte group broadcast to every lane.
__attribute__((target("avx512f,avx512vnni"), always_inline)) inline void DotU8S8Broadcast(
    __m512i& acc, __m512i u8, const void* s8x4) {
  __asm__("vpdpbusd %2%{1to16%}, %1, %0"
          : "+v"(acc)
          : "v"(u8), "m"(*static_cast<const int32_t*>(s8x4)));
}

// Sum of the 16 int32 lanes (GCC 12's _mm512_reduce_add_epi32 trips
// -Wmaybe-uninitialized).
__attribute__((target("avx512f"), always_inline)) inline int32_t SumLanes(__m512i v) {
  alignas(64) int32_t lanes[16];
  _mm512_store_si512(lanes, v);
  int32_t s = 0;
  for (int32_t x : lanes) s += x;
  return s;
}

}  // namespace hydra::fast
#endif
