// Reading and patching the fields of a blob's bytes (layout in
// runtime/blob/blob_format.h), for tests that damage blobs on purpose.
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "blob/blob_format.h"
#include "blob_seal.h"
#include "byte_files.h"

namespace hydra::testing {

template <typename T>
T Get(const Bytes& b, size_t off) {
  T v;
  std::memcpy(&v, b.data() + off, sizeof(T));
  return v;
}
template <typename T>
void Put(Bytes& b, size_t off, T v) {
  std::memcpy(b.data() + off, &v, sizeof(T));
}

inline size_t EntryOffset(const Bytes& b, const std::string& name) {
  const uint64_t table = Get<uint64_t>(b, blob::kOffTableOffset);
  const uint32_t count = Get<uint32_t>(b, blob::kOffTensorCount);
  for (uint32_t i = 0; i < count; ++i) {
    const size_t e = table + size_t{i} * blob::kEntrySize;
    if (name == reinterpret_cast<const char*>(b.data() + e)) return e;
  }
  ADD_FAILURE() << "no tensor " << name;
  return 0;
}

// File offset of tensor `name`'s data, or (scales) of its int8 scales.
inline size_t DataAt(const Bytes& b, const std::string& name, bool scales = false) {
  const size_t e = EntryOffset(b, name);
  return Get<uint64_t>(b, blob::kOffDataOffset) +
         Get<uint64_t>(b, e + (scales ? blob::kEntScaleOffset : blob::kEntDataOffset));
}

// The config (or reference metadata) JSON as text.
inline std::string ConfigText(const Bytes& b) {
  return std::string(
      reinterpret_cast<const char*>(b.data()) + Get<uint64_t>(b, blob::kOffConfigOffset),
      Get<uint64_t>(b, blob::kOffConfigSize));
}

// Replaces the first `from` in the config JSON by `to` (same length) and
// reseals; fails the test when `from` is absent.
inline void EditConfig(Bytes& b, const std::string& from, const std::string& to) {
  ASSERT_EQ(from.size(), to.size()) << from << " -> " << to;
  const size_t at = ConfigText(b).find(from);
  ASSERT_NE(at, std::string::npos) << from << " in " << ConfigText(b);
  std::memcpy(b.data() + Get<uint64_t>(b, blob::kOffConfigOffset) + at, to.data(), to.size());
  Reseal(b);
}

}  // namespace hydra::testing
