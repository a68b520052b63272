// The instruction sets the fast kernels may use, detected once per process.
// The environment variable HYDRA_CPU caps them so every kernel variant can be
// run (and tested) on one machine: baseline | avx2 | avx512 | avx512vnni on
// x86-64, baseline | dotprod | fp16 on aarch64. A cap never enables what the CPU
// lacks; an unrecognised value means baseline.
#pragma once

namespace hydra::fast {

struct CpuFeatures {
  bool avx2_fma = false;          // x86: AVX2 + FMA + F16C
  bool avx512 = false;            // x86: AVX-512 F/BW/VL
  bool avx512_vnni = false;       // x86: AVX-512 VNNI (vpdpbusd)
  bool dotprod = false;           // aarch64: SDOT / UDOT
  bool fp16 = false;              // aarch64: FP16 arithmetic (FMLA on half vectors)
  const char* name = "baseline";  // the best level in use
};

const CpuFeatures& Cpu();

}  // namespace hydra::fast
