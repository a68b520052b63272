// CRC-32 (IEEE 802.3 / zlib polynomial), computed by zlib.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hydra {

uint32_t Crc32(const void* data, size_t size);
// The CRC of the bytes `crc` covers followed by `data`: Crc32(a + b) ==
// Crc32Update(Crc32(a), b), and Crc32Update(0, x) == Crc32(x).
uint32_t Crc32Update(uint32_t crc, const void* data, size_t size);

}  // namespace hydra
