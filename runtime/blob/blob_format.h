// On-disk constants of the blob (mirror of exporter/blob_format.py).
#pragma once

#include <cstddef>
#include <cstdint>

namespace hydra::blob {

constexpr char kMagic[8] = {'H', 'Y', 'D', 'R', 'A', 'R', 'T', 'B'};
constexpr uint32_t kVersion = 3;                  // canonical weight layouts
constexpr uint32_t kMinVersion = 1;               // no metadata section
constexpr uint32_t kLastKernelLayoutVersion = 2;  // 1, 2: the old kernel layouts
constexpr uint32_t kHeaderSize = 128;
constexpr uint32_t kEntrySize = 128;
constexpr uint32_t kAlignment = 64;
constexpr uint32_t kEndianTag = 0x01020304;
constexpr uint32_t kChecksumCrc32 = 1;
// Set exactly in version 3 blobs (canonical layouts), so a flipped version
// bit cannot pass for another version.
constexpr uint32_t kFlagCanonical = 1;
constexpr size_t kNameBytes = 64;
constexpr uint32_t kMaxTensors = 1 << 16;
constexpr uint64_t kMaxConfigBytes = 1 << 20;
constexpr uint64_t kMaxMetadataBytes = 1 << 20;

// Header field offsets.
constexpr size_t kOffMagic = 0, kOffVersion = 8, kOffHeaderSize = 12, kOffFileSize = 16,
                 kOffEndian = 24, kOffFlags = 28, kOffConfigOffset = 32, kOffConfigSize = 40,
                 kOffTableOffset = 48, kOffTensorCount = 56, kOffEntrySize = 60,
                 kOffDataOffset = 64, kOffDataSize = 72, kOffAlignment = 80, kOffChecksumKind = 84,
                 kOffChecksum = 88, kOffMetadataOffset = 92, kOffMetadataSize = 100,
                 kOffReserved = 108;
// Tensor entry field offsets.
constexpr size_t kEntName = 0, kEntDtype = 64, kEntRank = 68, kEntDims = 72, kEntDataOffset = 88,
                 kEntDataBytes = 96, kEntScaleOffset = 104, kEntScaleCount = 112,
                 kEntQuantAxis = 116, kEntReserved = 120;

}  // namespace hydra::blob
