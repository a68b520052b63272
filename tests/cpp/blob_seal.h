// Re-sealing a blob container's CRC-32 after a deliberate change, so that the
// change reaches the checks behind the checksum (tests and fuzz harnesses).
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

#include "blob/blob_format.h"
#include "util/crc32.h"

namespace hydra::testing {

// Stores the CRC of everything after the header; bytes shorter than the
// header are left alone.
inline void Reseal(std::vector<uint8_t>& b) {
  if (b.size() < blob::kHeaderSize) return;
  const uint32_t crc = Crc32(b.data() + blob::kHeaderSize, b.size() - blob::kHeaderSize);
  std::memcpy(b.data() + blob::kOffChecksum, &crc, sizeof crc);
}

}  // namespace hydra::testing
