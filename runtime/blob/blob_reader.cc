// Blob validation. Rule: every offset and size read from the file is checked
// against the real length before it is used, with overflow-safe arithmetic.
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <unordered_set>

#include "blob/blob_format.h"
#include "hydra/blob.h"
#include "util/crc32.h"
#include "util/json.h"
#include "util/regular_file.h"
#include "util/status_macros.h"

namespace hydra {
namespace {

using namespace blob;

template <typename T>
T Load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

Status Corrupt(const std::string& what) { return Status(StatusCode::kCorrupt, "blob: " + what); }

// a + b <= limit without overflow.
bool RangeFits(uint64_t offset, uint64_t length, uint64_t limit) {
  return offset <= limit && length <= limit - offset;
}

bool MulOverflows(uint64_t a, uint64_t b, uint64_t* out) {
  return __builtin_mul_overflow(a, b, out);
}

std::string U64(uint64_t v) { return std::to_string(v); }

// Offset of the first non-zero byte in p[begin, end), or end.
uint64_t FirstNonZero(const uint8_t* p, uint64_t begin, uint64_t end) {
  for (uint64_t i = begin; i < end; ++i)
    if (p[i] != 0) return i;
  return end;
}

// The fixed header fields: magic, endianness, version (*version_out, also
// when it is refused), sizes, flags, alignment, checksum kind, reserved bytes.
Status CheckHeader(const uint8_t* p, size_t size, uint32_t* version_out) {
  if (p == nullptr || size < kHeaderSize)
    return Corrupt("file is " + U64(size) + " bytes, shorter than the " + U64(kHeaderSize) +
                   "-byte header");
  if (std::memcmp(p + kOffMagic, kMagic, sizeof(kMagic)) != 0)
    return Corrupt("bad magic (not a hydra-rt blob)");
  if (Load<uint32_t>(p + kOffEndian) != kEndianTag)
    return Corrupt("endian tag mismatch (file or host is not little-endian)");
  const uint32_t version = Load<uint32_t>(p + kOffVersion);
  *version_out = version;
  if (version < kMinVersion || version > kVersion)
    return Status(StatusCode::kUnsupported, "blob: format version " + U64(version) +
                                                " is not supported (this build reads versions " +
                                                U64(kMinVersion) + ".." + U64(kVersion) + ")");
  if (Load<uint32_t>(p + kOffHeaderSize) != kHeaderSize)
    return Corrupt("header_size is " + U64(Load<uint32_t>(p + kOffHeaderSize)) + ", expected " +
                   U64(kHeaderSize));
  const uint64_t file_size = Load<uint64_t>(p + kOffFileSize);
  if (file_size != size)
    return Corrupt("header file_size is " + U64(file_size) + " but the file has " + U64(size) +
                   " bytes (truncated or appended)");
  const uint32_t flags = Load<uint32_t>(p + kOffFlags);
  const uint32_t want_flags = version > kLastKernelLayoutVersion ? kFlagCanonical : 0;
  if (flags != want_flags)
    return Status(StatusCode::kUnsupported, "blob: flags " + U64(flags) + " with format version " +
                                                U64(version) + " (expected " + U64(want_flags) +
                                                ")");
  if (Load<uint32_t>(p + kOffAlignment) != kAlignment)
    return Corrupt("alignment is " + U64(Load<uint32_t>(p + kOffAlignment)) + ", expected 64");
  if (Load<uint32_t>(p + kOffChecksumKind) != kChecksumCrc32)
    return Status(StatusCode::kUnsupported,
                  "blob: unknown checksum kind " + U64(Load<uint32_t>(p + kOffChecksumKind)));
  const size_t reserved_from = version == 1 ? kOffMetadataOffset : kOffReserved;
  for (size_t i = reserved_from; i < kHeaderSize; ++i)
    if (p[i] != 0) return Corrupt("reserved header byte " + U64(i) + " is not zero");
  return Status::Ok();
}

// Where the header says the sections are.
struct Layout {
  uint64_t config_offset = 0, config_size = 0;
  uint64_t meta_offset = 0, meta_size = 0;  // version 2: optional metadata
  uint64_t header_end = 0;                  // where the table may start
  uint64_t table_offset = 0, table_bytes = 0;
  uint32_t count = 0;  // tensors
  uint64_t data_offset = 0, data_size = 0;
};

// The sections' ranges: in order, inside the file, the data section at its end.
Status ReadLayout(const uint8_t* p, size_t size, Layout* l) {
  l->config_offset = Load<uint64_t>(p + kOffConfigOffset);
  l->config_size = Load<uint64_t>(p + kOffConfigSize);
  if (l->config_offset < kHeaderSize || !RangeFits(l->config_offset, l->config_size, size))
    return Corrupt("config range [" + U64(l->config_offset) + ", +" + U64(l->config_size) +
                   ") is outside the file (" + U64(size) + " bytes)");
  if (l->config_size == 0 || l->config_size > kMaxConfigBytes)
    return Corrupt("config_size " + U64(l->config_size) + " is outside 1.." + U64(kMaxConfigBytes));

  // Version 2: an optional metadata section between the config and the table.
  l->meta_offset = Load<uint64_t>(p + kOffMetadataOffset);
  l->meta_size = Load<uint64_t>(p + kOffMetadataSize);
  l->header_end = l->config_offset + l->config_size;  // where the table may start
  if (l->meta_size == 0 && l->meta_offset != 0)
    return Corrupt("metadata_offset is " + U64(l->meta_offset) + " with metadata_size 0");
  if (l->meta_size > 0) {
    if (l->meta_size > kMaxMetadataBytes)
      return Corrupt("metadata_size " + U64(l->meta_size) + " exceeds " + U64(kMaxMetadataBytes));
    if (l->meta_offset < l->header_end || !RangeFits(l->meta_offset, l->meta_size, size))
      return Corrupt("metadata range [" + U64(l->meta_offset) + ", +" + U64(l->meta_size) +
                     ") must follow the config and lie inside the file (" + U64(size) + " bytes)");
    l->header_end = l->meta_offset + l->meta_size;
  }

  l->table_offset = Load<uint64_t>(p + kOffTableOffset);
  l->count = Load<uint32_t>(p + kOffTensorCount);
  if (Load<uint32_t>(p + kOffEntrySize) != kEntrySize)
    return Corrupt("table_entry_size is " + U64(Load<uint32_t>(p + kOffEntrySize)) + ", expected " +
                   U64(kEntrySize));
  if (l->count > kMaxTensors) return Corrupt("tensor_count " + U64(l->count) + " exceeds 65536");
  MulOverflows(l->count, kEntrySize, &l->table_bytes);  // cannot overflow: count <= 65536
  if (l->table_offset < l->header_end || l->table_offset % 8 != 0 ||
      !RangeFits(l->table_offset, l->table_bytes, size))
    return Corrupt("tensor table [" + U64(l->table_offset) + ", +" + U64(l->table_bytes) +
                   ") is misplaced or outside the file (" + U64(size) + " bytes)");

  l->data_offset = Load<uint64_t>(p + kOffDataOffset);
  l->data_size = Load<uint64_t>(p + kOffDataSize);
  if (l->data_offset % kAlignment != 0 || l->data_offset < l->table_offset + l->table_bytes ||
      !RangeFits(l->data_offset, l->data_size, size) || l->data_offset + l->data_size != size)
    return Corrupt("data section [" + U64(l->data_offset) + ", +" + U64(l->data_size) +
                   ") must be 64-aligned, follow the table and end at the file end (" + U64(size) +
                   ")");
  return Status::Ok();
}

// Padding is zero (the writer zero-fills): every byte of the file is either
// checked or covered by a field, so no change to it goes unnoticed. The
// metadata section, if any, is a JSON object.
Status CheckGapsAndMetadata(const uint8_t* p, const Layout& l) {
  const uint64_t gaps[][2] = {
      {kHeaderSize, l.config_offset},
      {l.config_offset + l.config_size, l.meta_size ? l.meta_offset : l.table_offset},
      {l.header_end, l.table_offset},
      {l.table_offset + l.table_bytes, l.data_offset}};
  for (const auto& gap : gaps)
    if (const uint64_t at = FirstNonZero(p, gap[0], gap[1]); at != gap[1])
      return Corrupt("padding byte " + U64(at) + " between sections is not zero");
  if (l.meta_size > 0) {
    json::Value document;
    const Status parsed = json::Parse(
        std::string_view(reinterpret_cast<const char*>(p) + l.meta_offset, l.meta_size), &document);
    if (!parsed.ok()) return Corrupt("metadata section: " + parsed.message());
    if (!document.is_object()) return Corrupt("metadata section is not a JSON object");
  }
  return Status::Ok();
}

// A tensor's (or its scales') bytes in the data section.
struct Range {
  uint64_t begin, end;
  size_t tensor;
};

// Table entry i as a view into the data section; its ranges go to *ranges
// and its name to *names (which must not hold it yet).
Status ParseEntry(const uint8_t* p, const Layout& l, uint32_t i,
                  std::unordered_set<std::string>* names, std::vector<Range>* ranges,
                  TensorView* out) {
  const uint8_t* e = p + l.table_offset + uint64_t{i} * kEntrySize;
  const std::string where = "tensor entry " + U64(i);
  const char* raw_name = reinterpret_cast<const char*>(e + kEntName);
  const size_t name_len = strnlen(raw_name, kNameBytes);
  if (name_len == 0 || name_len == kNameBytes)
    return Corrupt(where + ": name is empty or not NUL-terminated within 64 bytes");
  for (size_t k = name_len; k < kNameBytes; ++k)
    if (raw_name[k] != 0) return Corrupt(where + ": name padding is not zero");
  TensorView t;
  t.name.assign(raw_name, name_len);
  for (char c : t.name)
    if (c < 0x21 || c > 0x7E) return Corrupt(where + ": name has a non-printable byte");
  const std::string tw = "tensor '" + t.name + "'";
  if (!names->insert(t.name).second) return Corrupt(tw + " appears twice in the table");
  const uint32_t dtype = Load<uint32_t>(e + kEntDtype);
  if (dtype < 1 || dtype > 6) return Corrupt(tw + ": unknown dtype " + U64(dtype));
  t.dtype = static_cast<DType>(dtype);
  const uint32_t rank = Load<uint32_t>(e + kEntRank);
  if (rank > 4) return Corrupt(tw + ": rank " + U64(rank) + " > 4");
  t.rank = static_cast<int>(rank);
  uint64_t numel = 1;
  for (uint32_t d = 0; d < 4; ++d) {
    const uint32_t dim = Load<uint32_t>(e + kEntDims + 4 * d);
    if (d < rank && dim == 0) return Corrupt(tw + ": dimension " + U64(d) + " is zero");
    if (d >= rank && dim != 0) return Corrupt(tw + ": unused dimension " + U64(d) + " set");
    if (d < rank) {
      t.dims[d] = dim;
      if (MulOverflows(numel, dim, &numel)) return Corrupt(tw + ": element count overflows");
    }
  }
  uint64_t want_bytes = 0;
  if (MulOverflows(numel, DTypeSize(t.dtype), &want_bytes))
    return Corrupt(tw + ": byte size overflows");
  const uint64_t off = Load<uint64_t>(e + kEntDataOffset);
  const uint64_t bytes = Load<uint64_t>(e + kEntDataBytes);
  if (bytes != want_bytes)
    return Corrupt(tw + ": data_bytes " + U64(bytes) + " disagrees with shape " + t.ShapeString() +
                   " " + DTypeName(t.dtype) + " (" + U64(want_bytes) + ")");
  if (off % kAlignment != 0) return Corrupt(tw + ": data offset " + U64(off) + " not 64-aligned");
  if (!RangeFits(off, bytes, l.data_size))
    return Corrupt(tw + ": data [" + U64(off) + ", +" + U64(bytes) +
                   ") is out of bounds of the data section (" + U64(l.data_size) + " bytes)");
  t.data = p + l.data_offset + off;
  t.bytes = bytes;
  ranges->push_back({off, off + bytes, i});
  const uint64_t scale_off = Load<uint64_t>(e + kEntScaleOffset);
  const uint32_t scale_count = Load<uint32_t>(e + kEntScaleCount);
  const uint32_t axis = Load<uint32_t>(e + kEntQuantAxis);
  if (t.dtype == DType::kI8 || t.dtype == DType::kI16) {
    if (axis >= rank) return Corrupt(tw + ": quantization axis " + U64(axis) + " >= rank");
    if (scale_count != t.dims[axis])
      return Corrupt(tw + ": " + U64(scale_count) + " scales for " + U64(t.dims[axis]) +
                     " channels");
    if (scale_off % kAlignment != 0 ||
        !RangeFits(scale_off, uint64_t{scale_count} * 4, l.data_size))
      return Corrupt(tw + ": scales out of bounds or misaligned");
    t.scales = reinterpret_cast<const float*>(p + l.data_offset + scale_off);
    t.scale_count = scale_count;
    t.quant_axis = static_cast<int>(axis);
    ranges->push_back({scale_off, scale_off + uint64_t{scale_count} * 4, i});
  } else if (scale_off != 0 || scale_count != 0 || axis != 0) {
    return Corrupt(tw + ": scale fields set on a " + DTypeName(t.dtype) + " tensor");
  }
  if (Load<uint64_t>(e + kEntReserved) != 0) return Corrupt(tw + ": reserved field not zero");
  *out = std::move(t);
  return Status::Ok();
}

// No two ranges overlap, and the data section is zero outside them.
Status CheckDataRanges(std::vector<Range> ranges, const std::vector<TensorView>& tensors,
                       const uint8_t* data, uint64_t data_size) {
  std::sort(ranges.begin(), ranges.end(),
            [](const Range& a, const Range& b) { return a.begin < b.begin; });
  for (size_t i = 1; i < ranges.size(); ++i)
    if (ranges[i].begin < ranges[i - 1].end)
      return Corrupt("tensors '" + tensors[ranges[i - 1].tensor].name + "' and '" +
                     tensors[ranges[i].tensor].name + "' overlap in the data section");
  for (size_t i = 0; i <= ranges.size(); ++i) {
    const uint64_t begin = i == 0 ? 0 : ranges[i - 1].end;
    const uint64_t end = i == ranges.size() ? data_size : ranges[i].begin;
    if (const uint64_t at = FirstNonZero(data, begin, end); at != end)
      return Corrupt("data section padding byte " + U64(at) + " is not zero");
  }
  return Status::Ok();
}

}  // namespace

const char* DTypeName(DType dtype) {
  switch (dtype) {
    case DType::kF32:
      return "f32";
    case DType::kF16:
      return "f16";
    case DType::kI8:
      return "i8";
    case DType::kU8:
      return "u8";
    case DType::kBf16:
      return "bf16";
    case DType::kI16:
      return "i16";
  }
  return "?";
}

size_t DTypeSize(DType dtype) {
  switch (dtype) {
    case DType::kF32:
      return 4;
    case DType::kF16:
    case DType::kBf16:
    case DType::kI16:
      return 2;
    case DType::kI8:
    case DType::kU8:
      return 1;
  }
  return 0;
}

int64_t TensorView::numel() const {
  int64_t n = 1;
  for (int i = 0; i < rank; ++i) n *= dims[i];
  return n;
}

std::string TensorView::ShapeString() const {
  std::string s = "[";
  for (int i = 0; i < rank; ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + "]";
}

Blob::~Blob() {
  if (mapping_ != nullptr) munmap(mapping_, size_);
}

const TensorView* Blob::Find(std::string_view name) const {
  for (const auto& t : tensors_)
    if (t.name == name) return &t;
  return nullptr;
}

Status Blob::Open(const std::string& path, std::unique_ptr<Blob>* out) {
  int fd = -1;
  uint64_t file_size = 0;
  Status opened = OpenRegularFile(path, &fd, &file_size);
  if (!opened.ok()) return opened;
  const size_t size = static_cast<size_t>(file_size);
  if (size < kHeaderSize) {
    ::close(fd);
    return Corrupt(path + " is " + U64(size) + " bytes, shorter than the " + U64(kHeaderSize) +
                   "-byte header");
  }
  void* map = mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  const int mmap_errno = errno;
  ::close(fd);
  if (map == MAP_FAILED)
    return Status(StatusCode::kIoError, "cannot mmap " + path + ": " + std::strerror(mmap_errno));
  std::unique_ptr<Blob> b(new Blob());
  b->mapping_ = map;
  b->size_ = size;
  Status s = b->Parse(static_cast<const uint8_t*>(map), size);
  if (!s.ok()) return Status(s.code(), s.message() + " (file " + path + ")");
  *out = std::move(b);
  return Status::Ok();
}

// CRC-32 of every byte after the header. A mapped file is summed in chunks
// whose pages are given back as it goes, so checking a large blob does not
// leave all of it resident (the runtime touches only what it uses).
uint32_t Blob::ChecksumBody(const uint8_t* p, size_t size) const {
  constexpr size_t kChunk = size_t{4} << 20;
  uint32_t crc = 0;
  for (size_t at = kHeaderSize; at < size; at += kChunk) {
    const size_t n = std::min(kChunk, size - at);
    crc = Crc32Update(crc, p + at, n);
    ReleaseRange(p + at, n);
  }
  return crc;
}

void Blob::ReleaseRange(const void* begin, size_t bytes) const {
  if (mapping_ == nullptr || bytes == 0) return;
  const uintptr_t page = static_cast<uintptr_t>(sysconf(_SC_PAGESIZE));
  const uintptr_t b = reinterpret_cast<uintptr_t>(begin), e = b + bytes;
  const uintptr_t first = (b + page - 1) / page * page, last = e / page * page;
  if (first < last) madvise(reinterpret_cast<void*>(first), last - first, MADV_DONTNEED);
}

void Blob::ReleasePages(const TensorView& t, size_t offset, size_t bytes) const {
  if (offset >= t.bytes) return;
  ReleaseRange(static_cast<const uint8_t*>(t.data) + offset, std::min(bytes, t.bytes - offset));
}

Status Blob::FromMemory(const void* data, size_t size, std::unique_ptr<Blob>* out) {
  std::unique_ptr<Blob> b(new Blob());
  b->size_ = size;
  Status s = b->Parse(static_cast<const uint8_t*>(data), size);
  if (!s.ok()) return s;
  *out = std::move(b);
  return Status::Ok();
}

Status Blob::Parse(const uint8_t* p, size_t size) {
  HYDRA_RETURN_IF_ERROR(CheckHeader(p, size, &version_));
  Layout l;
  HYDRA_RETURN_IF_ERROR(ReadLayout(p, size, &l));
  const uint32_t crc = ChecksumBody(p, size);
  if (crc != Load<uint32_t>(p + kOffChecksum))
    return Corrupt("checksum mismatch (stored " + U64(Load<uint32_t>(p + kOffChecksum)) +
                   ", computed " + U64(crc) + "): the file is damaged");
  crc32_ = crc;
  HYDRA_RETURN_IF_ERROR(CheckGapsAndMetadata(p, l));
  config_ = std::string_view(reinterpret_cast<const char*>(p + l.config_offset), l.config_size);
  metadata_ = std::string_view(reinterpret_cast<const char*>(p + l.meta_offset), l.meta_size);

  std::vector<Range> ranges;
  std::unordered_set<std::string> names;
  tensors_.clear();
  tensors_.reserve(l.count);
  for (uint32_t i = 0; i < l.count; ++i) {
    TensorView t;
    HYDRA_RETURN_IF_ERROR(ParseEntry(p, l, i, &names, &ranges, &t));
    tensors_.push_back(std::move(t));
  }
  return CheckDataRanges(std::move(ranges), tensors_, p + l.data_offset, l.data_size);
}

}  // namespace hydra
