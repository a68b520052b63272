// CRC-32 (IEEE 802.3 / zlib polynomial), slice-by-8.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hydra {

uint32_t Crc32(const void* data, size_t size);
// The CRC of the bytes behind `crc` (a Crc32 or Crc32Update result, 0 for
// none) followed by these: a CRC computed piece by piece.
uint32_t Crc32Update(uint32_t crc, const void* data, size_t size);

}  // namespace hydra
