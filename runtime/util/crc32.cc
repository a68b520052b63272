#include "util/crc32.h"

#include <zlib.h>

#include <algorithm>

namespace hydra {

uint32_t Crc32(const void* data, size_t size) { return Crc32Update(0, data, size); }

uint32_t Crc32Update(uint32_t crc, const void* data, size_t size) {
  // zlib's crc32() takes a uInt length: feed it in pieces below 4 GiB.
  constexpr size_t kPiece = size_t{1} << 30;
  const auto* p = static_cast<const Bytef*>(data);
  uLong c = crc;
  for (size_t done = 0; done < size;) {
    const size_t n = std::min(kPiece, size - done);
    c = crc32(c, p + done, static_cast<uInt>(n));
    done += n;
  }
  return static_cast<uint32_t>(c);
}

}  // namespace hydra
