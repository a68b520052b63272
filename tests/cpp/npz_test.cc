// The npz reader on crafted archives: each gives a named error, none reads
// out of bounds or overflows.
#include "io/npz.h"

#include <gtest/gtest.h>

#include <cstring>

#include "byte_files.h"
#include "fifo_guard.h"
#include "io/npz_writer.h"

namespace hydra {
namespace {

using testing::Bytes;
using testing::TempPath;

// WriteNpz's bytes for one f32 array "a" of shape [3, 1].
Bytes OneArrayNpz() {
  const std::vector<float> values = {1.f, 2.f, 3.f};
  const std::string path = TempPath(".good.npz");
  EXPECT_TRUE(WriteNpz(path, {{"a", {3, 1}, &values}}).ok());
  return testing::ReadBytes(path);
}

Status ReadBack(const Bytes& b, std::map<std::string, NpyArray>* out) {
  const std::string path = TempPath(".npz");
  testing::WriteBytes(path, b);
  return ReadNpz(path, "", out);
}

void PutLe(Bytes* b, size_t off, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) (*b)[off + i] = static_cast<uint8_t>(v >> (8 * i));
}

size_t CentralDirectory(const Bytes& b) {
  const size_t end = b.size() - 22;  // no archive comment
  return b[end + 16] | b[end + 17] << 8 | b[end + 18] << 16 | size_t{b[end + 19]} << 24;
}

TEST(Npz, WrittenArrayReadsBack) {
  std::map<std::string, NpyArray> arrays;
  const Status s = ReadBack(OneArrayNpz(), &arrays);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(arrays.count("a"), 1u);
  EXPECT_EQ(arrays["a"].Describe(), "f4 [3, 1]");
  float v[3];
  std::memcpy(v, arrays["a"].data.data(), sizeof v);
  EXPECT_EQ(v[2], 3.f);
}

TEST(Npz, NamedPipeIsAnErrorNotAHang) {
  const Status s = testing::ReadFromFifo(TempPath(".fifo.npz"), [](const std::string& path) {
    std::map<std::string, NpyArray> arrays;
    return ReadNpz(path, "", &arrays);
  });
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_NE(s.message().find("is a named pipe (FIFO), not a regular file"), std::string::npos)
      << s.message();
}

// The central entry's sizes are saturated (0xFFFFFFFF, "see zip64") and its
// zip64 extra field declares 24 bytes but holds none: the last entry ends
// just before the 22-byte end record, so reading them would leave the file.
TEST(Npz, Zip64ExtraFieldLongerThanTheEntryIsRejected) {
  Bytes b = OneArrayNpz();
  const size_t dir = CentralDirectory(b);
  const size_t name_len = b[dir + 28] | b[dir + 29] << 8;
  PutLe(&b, dir + 20, 0xFFFFFFFFu, 4);  // compressed size
  PutLe(&b, dir + 24, 0xFFFFFFFFu, 4);  // uncompressed size
  PutLe(&b, dir + 42, 0xFFFFFFFFu, 4);  // local header offset
  PutLe(&b, dir + 30, 4, 2);            // extra length: the field's header only
  const uint8_t field[4] = {0x01, 0x00, 24, 0x00};
  b.insert(b.begin() + dir + 46 + name_len, field, field + 4);
  std::map<std::string, NpyArray> arrays;
  const Status s = ReadBack(b, &arrays);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kCorrupt);
  EXPECT_NE(s.message().find("entry 'a.npy': extra field 1 declares 24 bytes, 0 remain"),
            std::string::npos)
      << s.message();
}

// A shape whose element count overflows int64: 3 * 9223372036854775807.
TEST(Npz, ShapeWhoseElementCountOverflowsIsRejected) {
  Bytes b = OneArrayNpz();
  const std::string text(b.begin(), b.end());
  const std::string shape = "(3,1), }", huge = "(3,9223372036854775807), }";
  const size_t at = text.find(shape);
  ASSERT_NE(at, std::string::npos);
  // Overwrite the header's space padding: the entry keeps its length.
  ASSERT_EQ(text.substr(at + shape.size(), huge.size() - shape.size()),
            std::string(huge.size() - shape.size(), ' '));
  std::memcpy(b.data() + at, huge.data(), huge.size());
  std::map<std::string, NpyArray> arrays;
  const Status s = ReadBack(b, &arrays);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kCorrupt);
  EXPECT_NE(s.message().find("the element count of shape f4 [3, 9223372036854775807] overflows"),
            std::string::npos)
      << s.message();
}

}  // namespace
}  // namespace hydra

namespace hydra {
namespace {

// The streaming writer in zip64 form, u8 and f32 entries appended in pieces,
// reads back (np.load reads the same files: tests/python/test_episode_recorder.py).
TEST(NpzWriter, Zip64EntriesAppendedInPiecesReadBack) {
  const std::string path = TempPath(".zip64.npz");
  std::unique_ptr<NpzWriter> w;
  ASSERT_TRUE(NpzWriter::Create(path, /*zip64=*/true, &w).ok());
  const uint8_t frames[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  ASSERT_TRUE(w->Begin("obs/image", NpyDtype::kU8, {2, 2, 1, 3}).ok());
  ASSERT_TRUE(w->Append(frames, 5).ok());
  ASSERT_TRUE(w->Append(frames + 5, 7).ok());
  ASSERT_TRUE(w->End().ok());
  const float v[2] = {0.5f, -2.f};
  ASSERT_TRUE(w->Begin("obs/g", NpyDtype::kF32, {2, 1}).ok());
  EXPECT_EQ(w->End().code(), StatusCode::kFailedPrecondition);  // 8 bytes short
  ASSERT_TRUE(w->Append(v, sizeof v).ok());
  EXPECT_EQ(w->Append(v, 1).code(), StatusCode::kFailedPrecondition);  // past the shape
  ASSERT_TRUE(w->End().ok());
  ASSERT_TRUE(w->Close().ok());
  std::map<std::string, NpyArray> arrays;
  const Status s = ReadNpz(path, "obs/", &arrays);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(arrays["obs/image"].Describe(), "u1 [2, 2, 1, 3]");
  EXPECT_EQ(arrays["obs/image"].data, std::vector<uint8_t>(frames, frames + 12));
  EXPECT_EQ(arrays["obs/g"].Describe(), "f4 [2, 1]");
  float g[2];
  std::memcpy(g, arrays["obs/g"].data.data(), sizeof g);
  EXPECT_EQ(g[1], -2.f);
}

}  // namespace
}  // namespace hydra
