// Kernel tests run once per CPU level of this architecture (a test
// parameter); a level the CPU cannot run is skipped with the reason.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "kernels/kernel_table.h"

namespace hydra {

inline ::testing::internal::ParamGenerator<CpuLevel> AllCpuLevels() {
  return ::testing::ValuesIn(ArchLevels());
}

inline std::string CpuLevelParamName(const ::testing::TestParamInfo<CpuLevel>& info) {
  return CpuLevelName(info.param);
}

}  // namespace hydra

// The kernel table of `level`, or a visible skip when this CPU lacks it.
#define HYDRA_KERNELS_OR_SKIP(level)                                                         \
  if (!::hydra::CpuRuns(level))                                                              \
    GTEST_SKIP() << "this CPU cannot run level " << ::hydra::CpuLevelName(level)             \
                 << " (best: " << ::hydra::CpuLevelName(::hydra::DetectedCpuLevel()) << ")"; \
  const ::hydra::KernelTable& kernels = ::hydra::KernelsFor(level)
