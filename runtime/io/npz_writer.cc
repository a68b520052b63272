#include "io/npz_writer.h"

#include <cerrno>
#include <cstring>

#include "io/zip_format.h"
#include "util/crc32.h"

namespace hydra {
namespace {

using namespace zip;

void Put(std::string* b, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b->push_back(static_cast<char>(v >> (8 * i)));
}

// The npy 1.0 header: magic, version, length, the dict padded to 64 bytes.
std::string NpyHeader(NpyDtype dtype, const std::vector<int64_t>& shape) {
  std::string dims = "(";
  for (size_t i = 0; i < shape.size(); ++i)
    dims += std::to_string(shape[i]) + (shape.size() == 1 || i + 1 < shape.size() ? "," : "");
  dims += ")";
  std::string dict = std::string("{'descr': '") + (dtype == NpyDtype::kF32 ? "<f4" : "|u1") +
                     "', 'fortran_order': False, 'shape': " + dims + ", }";
  while ((10 + dict.size() + 1) % 64 != 0) dict += ' ';
  dict += '\n';
  std::string b(kNpyMagic, 6);
  b.push_back(1);
  b.push_back(0);
  Put(&b, dict.size(), 2);
  return b + dict;
}

// The fields a local header and a central entry share: version needed, no
// flags, stored, 1980-01-01 00:00, crc, sizes (saturated for zip64), name
// length, extra length.
void Common(std::string* b, bool zip64, uint32_t crc, uint64_t size, size_t name, size_t extra) {
  for (uint64_t v : {zip64 ? 45 : 20, 0, 0, 0, 0x21}) Put(b, v, 2);
  Put(b, crc, 4);
  Put(b, zip64 ? k32 : size, 4);
  Put(b, zip64 ? k32 : size, 4);
  Put(b, name, 2);
  Put(b, extra, 2);
}

}  // namespace

NpzWriter::~NpzWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

Status NpzWriter::Create(const std::string& path, bool zip64, std::unique_ptr<NpzWriter>* out) {
  std::unique_ptr<NpzWriter> w(new NpzWriter());
  w->path_ = path;
  w->zip64_ = zip64;
  w->file_ = std::fopen(path.c_str(), "wb");
  if (w->file_ == nullptr)
    return Status(StatusCode::kIoError, "cannot write " + path + ": " + std::strerror(errno));
  *out = std::move(w);
  return Status::Ok();
}

Status NpzWriter::Fail(const std::string& what) {
  return Status(StatusCode::kIoError, "cannot write " + path_ + ": " + what);
}

Status NpzWriter::Write(const void* data, size_t bytes) {
  if (std::fwrite(data, 1, bytes, file_) != bytes) return Fail(std::strerror(errno));
  written_ += bytes;
  return Status::Ok();
}

Status NpzWriter::Begin(const std::string& key, NpyDtype dtype, const std::vector<int64_t>& shape) {
  if (file_ == nullptr || open_entry_)
    return Status(StatusCode::kFailedPrecondition, path_ + ": entry '" + key + "' begun too early");
  uint64_t count = 1;
  for (int64_t d : shape)
    if (d < 0 || __builtin_mul_overflow(count, static_cast<uint64_t>(d), &count))
      return Status(StatusCode::kInvalidArgument, path_ + ": entry '" + key + "': bad shape");
  const std::string header = NpyHeader(dtype, shape);
  Entry e;
  e.name = key + ".npy";
  e.offset = written_;
  e.size = header.size() + count * (dtype == NpyDtype::kF32 ? 4 : 1);
  if (!zip64_ && (e.size >= k32 || e.offset >= k32))
    return Status(StatusCode::kInvalidArgument, path_ + ": output larger than 4 GiB");
  std::string local;
  Put(&local, kLocalSig, 4);
  Common(&local, zip64_, 0, e.size, e.name.size(), zip64_ ? 20 : 0);
  local += e.name;
  if (zip64_) {
    Put(&local, 1, 2);  // zip64 extra: uncompressed and compressed size
    Put(&local, 16, 2);
    Put(&local, e.size, 8);
    Put(&local, e.size, 8);
  }
  Status s = Write(local.data(), local.size());
  if (s.ok()) s = Write(header.data(), header.size());
  if (!s.ok()) return s;
  e.crc = Crc32(header.data(), header.size());
  entries_.push_back(e);
  open_entry_ = true;
  remaining_ = e.size - header.size();
  return Status::Ok();
}

Status NpzWriter::Append(const void* data, size_t bytes) {
  if (!open_entry_ || bytes > remaining_)
    return Status(StatusCode::kFailedPrecondition,
                  path_ + ": more data than the entry's shape holds");
  Entry& e = entries_.back();
  e.crc = Crc32Update(e.crc, data, bytes);
  remaining_ -= bytes;
  return Write(data, bytes);
}

Status NpzWriter::End() {
  if (!open_entry_ || remaining_ != 0)
    return Status(StatusCode::kFailedPrecondition,
                  path_ + ": entry ended " + std::to_string(remaining_) + " bytes short");
  open_entry_ = false;
  // The CRC is known only now: patch it into the local header.
  const Entry& e = entries_.back();
  uint8_t crc[4];
  for (int i = 0; i < 4; ++i) crc[i] = static_cast<uint8_t>(e.crc >> (8 * i));
  if (std::fseek(file_, static_cast<long>(e.offset + 14), SEEK_SET) != 0 ||
      std::fwrite(crc, 1, 4, file_) != 4 || std::fseek(file_, 0, SEEK_END) != 0)
    return Fail(std::strerror(errno));
  return Status::Ok();
}

Status NpzWriter::Close() {
  if (file_ == nullptr || open_entry_)
    return Status(StatusCode::kFailedPrecondition, path_ + ": closed with an entry open");
  std::string dir;
  for (const Entry& e : entries_) {
    Put(&dir, kCentralSig, 4);
    Put(&dir, zip64_ ? 45 : 20, 2);  // made by
    Common(&dir, zip64_, e.crc, e.size, e.name.size(), zip64_ ? 28 : 0);
    for (int bytes : {2, 2, 2, 4}) Put(&dir, 0, bytes);  // comment, disk, attributes
    Put(&dir, zip64_ ? k32 : e.offset, 4);
    dir += e.name;
    if (zip64_) {
      Put(&dir, 1, 2);  // zip64 extra: uncompressed size, compressed size, offset
      Put(&dir, 24, 2);
      for (uint64_t v : {e.size, e.size, e.offset}) Put(&dir, v, 8);
    }
  }
  const uint64_t dir_offset = written_, n = entries_.size();
  if (!zip64_ && dir_offset + dir.size() >= k32)
    return Status(StatusCode::kInvalidArgument, path_ + ": output larger than 4 GiB");
  std::string end;
  if (zip64_) {
    const uint64_t end64 = dir_offset + dir.size();
    Put(&end, kZip64EndSig, 4);
    Put(&end, 44, 8);                             // size of the rest of this record
    for (uint64_t v : {45, 45}) Put(&end, v, 2);  // made by, needed
    for (int i = 0; i < 2; ++i) Put(&end, 0, 4);  // disks
    for (uint64_t v : {n, n, uint64_t{dir.size()}, dir_offset}) Put(&end, v, 8);
    Put(&end, kZip64LocatorSig, 4);
    Put(&end, 0, 4);
    Put(&end, end64, 8);
    Put(&end, 1, 4);  // disks
  }
  Put(&end, kEndSig, 4);
  const uint64_t n16 = zip64_ ? 0xFFFF : n;
  for (uint64_t v : {uint64_t{0}, uint64_t{0}, n16, n16}) Put(&end, v, 2);  // disks, entries
  Put(&end, zip64_ ? k32 : dir.size(), 4);
  Put(&end, zip64_ ? k32 : dir_offset, 4);
  Put(&end, 0, 2);  // comment length
  Status s = Write(dir.data(), dir.size());
  if (s.ok()) s = Write(end.data(), end.size());
  FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0 && s.ok()) s = Fail(std::strerror(errno));
  return s;
}

}  // namespace hydra
