#include "io/npz.h"

#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>

#include "io/npz_writer.h"
#include "io/zip_format.h"
#include "util/regular_file.h"

namespace hydra {
namespace {

using namespace zip;

// Bounds-checked little-endian reads over a byte buffer.
struct Bytes {
  const std::vector<uint8_t>& b;
  bool Has(uint64_t off, uint64_t n) const { return off <= b.size() && n <= b.size() - off; }
  uint64_t Le(uint64_t off, int n) const {
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = (v << 8) | b[off + i];
    return v;
  }
};

Status Corrupt(const std::string& path, const std::string& what) {
  return Status(StatusCode::kCorrupt, path + ": not a valid .npz (" + what + ")");
}

// The value after `'field':` in an npy header dict, up to the next top-level comma.
std::string HeaderField(const std::string& h, const std::string& field) {
  const size_t k = h.find("'" + field + "'");
  if (k == std::string::npos) return "";
  size_t i = h.find(':', k);
  if (i == std::string::npos) return "";
  size_t j = ++i;
  int depth = 0;
  for (; j < h.size(); ++j) {
    if (h[j] == '(') ++depth;
    if (h[j] == ')') --depth;
    if ((h[j] == ',' && depth == 0) || h[j] == '}') break;
  }
  std::string v = h.substr(i, j - i);
  const size_t a = v.find_first_not_of(" '\""), z = v.find_last_not_of(" '\"");
  return a == std::string::npos ? "" : v.substr(a, z - a + 1);
}

Status ParseNpy(const std::string& where, const uint8_t* p, uint64_t size, NpyArray* out) {
  if (size < 10 || std::memcmp(p, kNpyMagic, 6) != 0)
    return Status(StatusCode::kCorrupt, where + " is not an .npy array");
  const int major = p[6];
  uint64_t header_len = 0, start = 0;
  if (major == 1) {
    header_len = p[8] | (p[9] << 8);
    start = 10;
  } else if ((major == 2 || major == 3) && size >= 12) {
    header_len = p[8] | (p[9] << 8) | (uint64_t{p[10]} << 16) | (uint64_t{p[11]} << 24);
    start = 12;
  } else {
    return Status(StatusCode::kUnsupported,
                  where + ": npy format version " + std::to_string(major) + " is not supported");
  }
  if (header_len > size - start) return Status(StatusCode::kCorrupt, where + ": header truncated");
  const std::string h(reinterpret_cast<const char*>(p + start), header_len);
  const std::string descr = HeaderField(h, "descr");
  if (descr == "|u1" || descr == "<u1") {
    out->dtype = "u1";
  } else if (descr == "<f4" || descr == "<f8") {
    out->dtype = descr.substr(1);
  } else {
    return Status(StatusCode::kUnsupported,
                  where + ": dtype '" + descr + "' (only uint8, float32 and float64 are read)");
  }
  if (HeaderField(h, "fortran_order") != "False")
    return Status(StatusCode::kUnsupported, where + ": Fortran-order arrays are not supported");
  std::string shape = HeaderField(h, "shape");
  if (shape.size() < 2 || shape.front() != '(' || shape.back() != ')')
    return Status(StatusCode::kCorrupt, where + ": bad shape '" + shape + "'");
  out->shape.clear();
  shape = shape.substr(1, shape.size() - 2);
  for (size_t i = 0; i < shape.size();) {
    size_t j = shape.find(',', i);
    if (j == std::string::npos) j = shape.size();
    const std::string dim = shape.substr(i, j - i);
    if (dim.find_first_not_of(' ') != std::string::npos) {
      char* end = nullptr;
      const long long d = std::strtoll(dim.c_str(), &end, 10);
      if (d < 0 || end == dim.c_str()) return Status(StatusCode::kCorrupt, where + ": bad shape");
      out->shape.push_back(d);
    }
    i = j + 1;
  }
  int64_t count = 1;
  for (int64_t d : out->shape)
    if (__builtin_mul_overflow(count, d, &count))
      return Status(StatusCode::kCorrupt,
                    where + ": the element count of shape " + out->Describe() + " overflows");
  const uint64_t item = out->dtype == "u1" ? 1 : out->dtype == "f4" ? 4 : 8;
  const uint64_t body = size - start - header_len;
  if (static_cast<uint64_t>(count) > body / item)
    return Status(StatusCode::kCorrupt,
                  where + ": data is shorter than its shape " + out->Describe());
  const uint8_t* data = p + start + header_len;
  out->data.assign(data, data + count * item);
  return Status::Ok();
}

}  // namespace

int64_t NpyArray::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

std::string NpyArray::Describe() const {
  std::string s = dtype + " [";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

Status ReadNpz(const std::string& path, const std::string& prefix,
               std::map<std::string, NpyArray>* out) {
  std::vector<uint8_t> file;
  const Status s = ReadRegularFile(path, std::numeric_limits<uint64_t>::max(), &file);
  return s.ok() ? ParseNpz(path, file, prefix, out) : s;
}

Status ParseNpz(const std::string& path, const std::vector<uint8_t>& file,
                const std::string& prefix, std::map<std::string, NpyArray>* out) {
  Status s;
  const Bytes z{file};
  if (file.size() < 22) return Corrupt(path, "too short");
  uint64_t end = file.size() - 22;
  const uint64_t lowest = end > 0xFFFF ? end - 0xFFFF : 0;
  while (z.Le(end, 4) != kEndSig) {
    if (end == lowest) return Corrupt(path, "no end of central directory");
    --end;
  }
  uint64_t count = z.Le(end + 10, 2), dir = z.Le(end + 16, 4);
  if ((count == 0xFFFF || dir == k32) && end >= 20 && z.Le(end - 20, 4) == kZip64LocatorSig) {
    const uint64_t e64 = z.Le(end - 20 + 8, 8);
    if (!z.Has(e64, 56) || z.Le(e64, 4) != kZip64EndSig) return Corrupt(path, "zip64 end record");
    count = z.Le(e64 + 32, 8);
    dir = z.Le(e64 + 48, 8);
  }
  out->clear();
  for (uint64_t i = 0, at = dir; i < count; ++i) {
    if (!z.Has(at, 46) || z.Le(at, 4) != kCentralSig) return Corrupt(path, "central directory");
    const uint64_t flags = z.Le(at + 8, 2), method = z.Le(at + 10, 2);
    uint64_t csize = z.Le(at + 20, 4), usize = z.Le(at + 24, 4), local = z.Le(at + 42, 4);
    const uint64_t name_len = z.Le(at + 28, 2), extra_len = z.Le(at + 30, 2);
    const uint64_t comment_len = z.Le(at + 32, 2);
    if (!z.Has(at + 46, name_len + extra_len)) return Corrupt(path, "central directory");
    const std::string name(reinterpret_cast<const char*>(&file[at + 46]), name_len);
    const uint64_t next = at + 46 + name_len + extra_len + comment_len;
    std::string key = name;
    if (key.size() > 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key.resize(key.size() - 4);
    if (key.compare(0, prefix.size(), prefix) != 0) {
      at = next;
      continue;
    }
    // zip64 extra field: 8-byte sizes/offset for the fields saturated above.
    const uint64_t extra_end = at + 46 + name_len + extra_len;
    for (uint64_t x = at + 46 + name_len; x + 4 <= extra_end;) {
      const uint64_t id = z.Le(x, 2), n = z.Le(x + 2, 2);
      if (n > extra_end - x - 4)
        return Corrupt(path, "entry '" + name + "': extra field " + std::to_string(id) +
                                 " declares " + std::to_string(n) + " bytes, " +
                                 std::to_string(extra_end - x - 4) + " remain");
      uint64_t f = x + 4;
      if (id == 1) {
        for (uint64_t* v : {&usize, &csize, &local}) {
          if (*v != k32 || f + 8 > x + 4 + n) continue;
          *v = z.Le(f, 8);
          f += 8;
        }
      }
      x += 4 + n;
    }
    if (method != 0)
      return Status(StatusCode::kUnsupported,
                    path + ": entry '" + name +
                        "' is compressed (np.savez_compressed); write the file with np.savez");
    if (flags & 1) return Status(StatusCode::kUnsupported, path + ": encrypted entry " + name);
    if (!z.Has(local, 30) || z.Le(local, 4) != kLocalSig) return Corrupt(path, "local header");
    const uint64_t data = local + 30 + z.Le(local + 26, 2) + z.Le(local + 28, 2);
    if (csize != usize || !z.Has(data, csize)) return Corrupt(path, "entry '" + name + "' size");
    s = ParseNpy(path + ": '" + key + "'", &file[data], csize, &(*out)[key]);
    if (!s.ok()) return s;
    at = next;
  }
  return Status::Ok();
}

Status WriteNpz(const std::string& path, const std::vector<NpzEntry>& entries) {
  std::unique_ptr<NpzWriter> w;
  Status s = NpzWriter::Create(path, /*zip64=*/false, &w);
  for (size_t i = 0; s.ok() && i < entries.size(); ++i) {
    const NpzEntry& e = entries[i];
    s = w->Begin(e.key, NpyDtype::kF32, e.shape);
    if (s.ok()) s = w->Append(e.values->data(), e.values->size() * sizeof(float));
    if (s.ok()) s = w->End();
  }
  return s.ok() ? w->Close() : s;
}

}  // namespace hydra
