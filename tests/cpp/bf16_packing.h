// Canonical bf16 conv weights packed as a kernel table's conv_bf16 reads them.
#pragma once

#include <cstdint>
#include <vector>

#include "kernels/kernel_table.h"
#include "kernels/packing/weight_packing.h"

namespace hydra {

inline std::vector<uint16_t> PackedBf16(const KernelTable& k, const ConvShape& s,
                                        const std::vector<uint16_t>& oihw) {
  const bool quads = k.bf16_layout == Bf16Layout::kRowQuads;
  std::vector<uint16_t> packed(quads ? PackedConvRowQuadValues(s) : PackedConvRowPairValues(s));
  (quads ? PackConvRowQuads : PackConvRowPairs)(s, oihw.data(), packed.data());
  return packed;
}

}  // namespace hydra
