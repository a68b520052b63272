// CRC-32 (IEEE 802.3 / zlib polynomial), slice-by-8.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hydra {

uint32_t Crc32(const void* data, size_t size);

}  // namespace hydra
