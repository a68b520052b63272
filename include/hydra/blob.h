// Blob: a validated, read-only view of a hydra-rt blob file (see
// exporter/blob_format.py for the byte layout). Open() memory-maps the file
// and checks every header field, table entry and data range against the real
// file length with overflow-safe arithmetic, plus the CRC-32 of everything
// after the header, and that all padding between sections and tensors is
// zero. Any failure is a Status naming the field or tensor;
// nothing is read out of bounds. The same container carries policies
// (config "format": "hydra-policy") and parity references ("hydra-reference").
// Version 2 and later blobs may carry a metadata JSON document (the exporter's
// accuracy table, tools/accuracy_table.h); the reader checks only where it
// lies. Version 3 stores weights in canonical layouts, versions 1 and 2 in the
// runtime's old kernel layouts (the program builder reads both).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hydra/export.h"
#include "hydra/status.h"

namespace hydra {

// kI16: int16 weights with per-channel scales, as kI8 (the stem's int16 conv).
enum class DType : uint32_t { kF32 = 1, kF16 = 2, kI8 = 3, kU8 = 4, kBf16 = 5, kI16 = 6 };

HYDRA_API const char* DTypeName(DType dtype);
HYDRA_API size_t DTypeSize(DType dtype);

struct HYDRA_API TensorView {
  std::string name;
  DType dtype = DType::kF32;
  int rank = 0;
  std::array<int64_t, 4> dims{};  // dims[i] for i < rank
  const void* data = nullptr;     // 64-byte aligned, inside the mapping
  size_t bytes = 0;
  const float* scales = nullptr;  // i8 and i16 only: one scale per index along quant_axis
  size_t scale_count = 0;
  int quant_axis = 0;

  int64_t numel() const;
  const float* f32() const { return static_cast<const float*>(data); }
  const uint8_t* u8() const { return static_cast<const uint8_t*>(data); }
  std::string ShapeString() const;  // e.g. "[64, 3, 7, 7]"
};

class HYDRA_API Blob {
 public:
  // Maps and validates the file at `path`; anything but a regular file (a
  // FIFO, directory or device) is a kIoError naming what it is, never a hang.
  static Status Open(const std::string& path, std::unique_ptr<Blob>* out);
  // Validates `size` bytes the caller keeps alive for the Blob's lifetime.
  static Status FromMemory(const void* data, size_t size, std::unique_ptr<Blob>* out);

  ~Blob();
  Blob(const Blob&) = delete;
  Blob& operator=(const Blob&) = delete;

  std::string_view config_json() const { return config_; }
  std::string_view metadata_json() const { return metadata_; }  // empty when absent
  const std::vector<TensorView>& tensors() const { return tensors_; }
  const TensorView* Find(std::string_view name) const;  // nullptr when absent
  size_t size() const { return size_; }
  uint32_t version() const { return version_; }
  // CRC-32 of every byte after the header (verified at open).
  uint32_t checksum() const { return crc32_; }
  // Gives back the resident pages of an opened file that hold only bytes
  // [offset, offset + bytes) of `t`'s data (madvise MADV_DONTNEED), once they
  // have been copied elsewhere; the view stays valid and reads them from the
  // file again if touched. Nothing for FromMemory blobs (the memory is the
  // caller's).
  void ReleasePages(const TensorView& t, size_t offset = 0, size_t bytes = SIZE_MAX) const;

 private:
  Blob() = default;
  Status Parse(const uint8_t* data, size_t size);
  uint32_t ChecksumBody(const uint8_t* p, size_t size) const;
  void ReleaseRange(const void* begin, size_t bytes) const;

  void* mapping_ = nullptr;  // owned mmap, or nullptr for FromMemory
  size_t size_ = 0;
  uint32_t version_ = 0;
  uint32_t crc32_ = 0;
  std::string_view config_;
  std::string_view metadata_;
  std::vector<TensorView> tensors_;
};

}  // namespace hydra
