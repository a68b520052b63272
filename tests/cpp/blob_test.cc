// Damaged, truncated and crafted blobs: each gives a clear error, none crashes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <initializer_list>
#include <random>

#include "blob/blob_format.h"
#include "blob_bytes.h"
#include "fifo_guard.h"
#include "fixture_path.h"
#include "hydra/blob.h"
#include "hydra/policy.h"

namespace hydra {
namespace {

using testing::Bytes;
using testing::DataAt;
using testing::EntryOffset;
using testing::Get;
using testing::Put;
using testing::ReadBytes;
using testing::Reseal;

// A file per test: ctest runs the tests of this binary in parallel.
std::string WriteTemp(const Bytes& b) {
  const std::string path = testing::TempPath(".hblob");
  testing::WriteBytes(path, b);
  return path;
}

// `b` (a blob without metadata) with `metadata` between its config and its
// table; the table and data move by a multiple of 64 bytes.
Bytes WithMetadata(const Bytes& b, const std::string& metadata) {
  const uint64_t config_end =
      Get<uint64_t>(b, blob::kOffConfigOffset) + Get<uint64_t>(b, blob::kOffConfigSize);
  const uint64_t meta_offset = (config_end + 7) / 8 * 8;
  const uint64_t table = Get<uint64_t>(b, blob::kOffTableOffset);
  const uint64_t shift = (meta_offset + metadata.size() - table + 63) / 64 * 64 + 64;
  Bytes out(b.begin(), b.begin() + table);
  out.resize(table + shift, 0);
  out.insert(out.end(), b.begin() + table, b.end());
  std::fill(out.begin() + config_end, out.begin() + table + shift, 0);  // drops b's metadata
  std::memcpy(out.data() + meta_offset, metadata.data(), metadata.size());
  Put<uint64_t>(out, blob::kOffFileSize, out.size());
  Put<uint64_t>(out, blob::kOffTableOffset, table + shift);
  Put<uint64_t>(out, blob::kOffDataOffset, Get<uint64_t>(b, blob::kOffDataOffset) + shift);
  Put<uint64_t>(out, blob::kOffMetadataOffset, meta_offset);
  Put<uint64_t>(out, blob::kOffMetadataSize, metadata.size());
  Reseal(out);
  return out;
}

Bytes WithoutMetadata(Bytes b) {
  const uint64_t offset = Get<uint64_t>(b, blob::kOffMetadataOffset);
  std::fill(b.begin() + offset, b.begin() + offset + Get<uint64_t>(b, blob::kOffMetadataSize), 0);
  Put<uint64_t>(b, blob::kOffMetadataOffset, 0);
  Put<uint64_t>(b, blob::kOffMetadataSize, 0);
  Reseal(b);
  return b;
}

class BadBlob : public ::testing::Test {
 protected:
  void SetUp() override {
    good_ = ReadBytes(testing::Fixture("low_dim.hblob"));
    ASSERT_GT(good_.size(), 4096u);
  }
  // Blob-level error for these bytes; fails the test if the blob opens.
  std::string BlobError(const Bytes& b) {
    std::unique_ptr<Blob> blob;
    const Status s = Blob::Open(WriteTemp(b), &blob);
    EXPECT_FALSE(s.ok());
    return s.message();
  }
  // Policy-level error (the container is valid, its content is not).
  std::string PolicyError(const Bytes& b) {
    std::unique_ptr<Policy> p;
    const Status s = Policy::Load(WriteTemp(b), {}, &p);
    EXPECT_FALSE(s.ok());
    return s.message();
  }
  // Each scale written at row 2 of `tensor`'s scales is refused with its error.
  struct ScaleCase {
    float scale;
    const char* error;
  };
  void ExpectRowScalesRefused(const Bytes& blob, const char* tensor,
                              std::initializer_list<ScaleCase> cases) {
    for (const ScaleCase& c : cases) {
      Bytes b = blob;
      Put<float>(b, DataAt(b, tensor, true) + 4 * 2, c.scale);
      Reseal(b);
      const std::string error = PolicyError(b);
      EXPECT_NE(error.find(c.error), std::string::npos) << error;
    }
  }
  Bytes good_;
};

#define EXPECT_HAS(haystack, needle) \
  EXPECT_NE((haystack).find(needle), std::string::npos) << (haystack)

TEST_F(BadBlob, GoodBlobLoads) {
  std::unique_ptr<Policy> p;
  const Status s = Policy::Load(testing::Fixture("low_dim.hblob"), {}, &p);
  ASSERT_TRUE(s.ok()) << s.message();
}

TEST_F(BadBlob, NamedPipeIsAnErrorNotAHang) {
  const std::string fifo = ::testing::TempDir() + "/hydra_blob_fifo.hblob";
  const Status blob = testing::ReadFromFifo(fifo, [](const std::string& path) {
    std::unique_ptr<Blob> b;
    return Blob::Open(path, &b);
  });
  EXPECT_EQ(blob.code(), StatusCode::kIoError);
  EXPECT_HAS(blob.message(), fifo + " is a named pipe (FIFO), not a regular file");
  const Status policy = testing::ReadFromFifo(fifo, [](const std::string& path) {
    std::unique_ptr<Policy> p;
    return Policy::Load(path, {}, &p);
  });
  EXPECT_HAS(policy.message(), "is a named pipe (FIFO), not a regular file");
}

TEST_F(BadBlob, DirectoryAndDeviceAreErrors) {
  std::unique_ptr<Blob> b;
  EXPECT_HAS(Blob::Open(::testing::TempDir(), &b).message(), "is a directory, not a regular file");
  EXPECT_HAS(Blob::Open("/dev/null", &b).message(), "is a character device, not a regular file");
}

TEST_F(BadBlob, EmptyFile) { EXPECT_HAS(BlobError({}), "shorter than the 128-byte header"); }

TEST_F(BadBlob, HeaderOnly) {
  EXPECT_HAS(BlobError(Bytes(good_.begin(), good_.begin() + 128)), "truncated");
}

TEST_F(BadBlob, CutInsideTable) {
  const size_t cut = Get<uint64_t>(good_, blob::kOffTableOffset) + 200;
  EXPECT_HAS(BlobError(Bytes(good_.begin(), good_.begin() + cut)), "truncated");
}

TEST_F(BadBlob, CutInsideData) {
  EXPECT_HAS(BlobError(Bytes(good_.begin(), good_.end() - 1000)), "truncated");
}

TEST_F(BadBlob, TruncatedWithMatchingHeaderSizeStillFails) {
  // A crafted header claiming the shorter size: the data section no longer fits.
  Bytes b(good_.begin(), good_.end() - 1000);
  Put<uint64_t>(b, blob::kOffFileSize, b.size());
  Reseal(b);
  EXPECT_HAS(BlobError(b), "data section");
}

TEST_F(BadBlob, WrongMagic) {
  Bytes b = good_;
  b[0] = 'X';
  EXPECT_HAS(BlobError(b), "bad magic");
}

TEST_F(BadBlob, UnknownVersion) {
  Bytes b = good_;
  Put<uint32_t>(b, blob::kOffVersion, 7);
  EXPECT_HAS(BlobError(b), "format version 7 is not supported (this build reads versions 1..3)");
  Put<uint32_t>(b, blob::kOffVersion, 2);  // a kernel-layout version with the canonical flag
  EXPECT_HAS(BlobError(b), "blob: flags 1 with format version 2 (expected 0)");
}

TEST_F(BadBlob, PaddingAroundTheMetadataMustBeZero) {
  const std::string meta = "{\"format\": \"hydra-accuracy\"}";
  Bytes b = WithMetadata(good_, meta);
  const uint64_t meta_end =
      Get<uint64_t>(b, blob::kOffMetadataOffset) + Get<uint64_t>(b, blob::kOffMetadataSize);
  ASSERT_LT(meta_end, Get<uint64_t>(b, blob::kOffTableOffset));
  b[meta_end] = 1;
  Reseal(b);
  EXPECT_HAS(BlobError(b), "padding byte " + std::to_string(meta_end) + " between sections");
}

TEST_F(BadBlob, MetadataIsExposedAndTheBlobLoads) {
  const Bytes b = WithMetadata(good_, "{\"format\": \"hydra-accuracy\"}");
  std::unique_ptr<Blob> blob;
  ASSERT_TRUE(Blob::FromMemory(b.data(), b.size(), &blob).ok());
  EXPECT_EQ(blob->version(), 3u);
  EXPECT_EQ(blob->metadata_json(), "{\"format\": \"hydra-accuracy\"}");
  std::unique_ptr<Policy> p;
  const Status s = Policy::Load(WriteTemp(b), {}, &p);
  EXPECT_TRUE(s.ok()) << s.message();
  const Bytes without = WithoutMetadata(good_);
  std::unique_ptr<Blob> none;
  ASSERT_TRUE(Blob::FromMemory(without.data(), without.size(), &none).ok());
  EXPECT_TRUE(none->metadata_json().empty());
}

TEST_F(BadBlob, MetadataThatIsNotAJsonObjectIsRejected) {
  EXPECT_HAS(BlobError(WithMetadata(good_, "{\"a\": 1}x")), "metadata section: bad JSON at byte");
  EXPECT_HAS(BlobError(WithMetadata(good_, "[1]")), "metadata section is not a JSON object");
}

TEST_F(BadBlob, VersionOneWithMetadataFieldsIsRejected) {
  Bytes b = WithMetadata(good_, "{}");
  Put<uint32_t>(b, blob::kOffVersion, 1);
  Put<uint32_t>(b, blob::kOffFlags, 0);
  EXPECT_HAS(BlobError(b), "reserved header byte 92 is not zero");
}

TEST_F(BadBlob, MetadataOverlappingTheConfigOrTheTableIsRejected) {
  Bytes b = WithMetadata(good_, "{}");
  Put<uint64_t>(b, blob::kOffMetadataOffset, Get<uint64_t>(b, blob::kOffConfigOffset));
  Reseal(b);
  EXPECT_HAS(BlobError(b), "metadata range");
  b = WithMetadata(good_, "{}");
  Put<uint64_t>(b, blob::kOffMetadataSize, Get<uint64_t>(b, blob::kOffTableOffset));
  Reseal(b);
  EXPECT_HAS(BlobError(b), "tensor table");
  b = WithMetadata(good_, "{}");
  Put<uint64_t>(b, blob::kOffMetadataSize, 0);
  Reseal(b);
  EXPECT_HAS(BlobError(b), "metadata_offset is");
}

TEST_F(BadBlob, ChecksumMismatch) {
  Bytes b = good_;
  b[b.size() - 5] ^= 0x40;
  EXPECT_HAS(BlobError(b), "checksum mismatch");
}

TEST_F(BadBlob, TensorOutOfBounds) {
  Bytes b = good_;
  const size_t e = EntryOffset(b, "lstm.0.weight_hh");
  Put<uint64_t>(b, e + blob::kEntDataOffset, Get<uint64_t>(b, blob::kOffDataSize));
  Reseal(b);
  EXPECT_HAS(BlobError(b), "'lstm.0.weight_hh': data");
  EXPECT_HAS(BlobError(b), "out of bounds");
}

TEST_F(BadBlob, HugeOffsetDoesNotOverflow) {
  Bytes b = good_;
  const size_t e = EntryOffset(b, "lstm.0.bias_ih");
  Put<uint64_t>(b, e + blob::kEntDataOffset, ~uint64_t{63});
  Reseal(b);
  EXPECT_HAS(BlobError(b), "out of bounds");
}

TEST_F(BadBlob, OverlappingTensors) {
  Bytes b = good_;
  const size_t a = EntryOffset(b, "lstm.0.bias_ih"), c = EntryOffset(b, "lstm.1.bias_ih");
  Put<uint64_t>(b, c + blob::kEntDataOffset, Get<uint64_t>(b, a + blob::kEntDataOffset));
  Reseal(b);
  EXPECT_HAS(BlobError(b), "overlap");
}

TEST_F(BadBlob, DuplicateName) {
  Bytes b = good_;
  const size_t a = EntryOffset(b, "lstm.0.bias_ih"), c = EntryOffset(b, "lstm.1.bias_ih");
  std::memcpy(b.data() + c, b.data() + a, blob::kNameBytes);
  Reseal(b);
  EXPECT_HAS(BlobError(b), "'lstm.0.bias_ih' appears twice");
}

TEST_F(BadBlob, ShapeDisagreesWithConfig) {
  Bytes b = good_;
  const size_t e = EntryOffset(b, "post_lstm.weight");  // [400, 400] -> [200, 800]
  Put<uint32_t>(b, e + blob::kEntDims, 200);
  Put<uint32_t>(b, e + blob::kEntDims + 4, 800);
  Reseal(b);
  EXPECT_HAS(PolicyError(b),
             "tensor 'post_lstm.weight' has shape [200, 800], the config needs [400, 400]");
}

TEST_F(BadBlob, MissingTensor) {
  Bytes b = good_;
  const size_t e = EntryOffset(b, "mode.1.bias");
  std::memcpy(b.data() + e, "mode.1.bias_renamed", 19);
  Reseal(b);
  EXPECT_HAS(PolicyError(b), "tensor 'mode.1.bias' [200] is missing");
}

TEST_F(BadBlob, NaNWeightIsRejected) {
  Bytes b = good_;
  Put<float>(b, DataAt(b, "sparse.2.weight") + 4 * 17, std::nanf(""));
  Reseal(b);
  EXPECT_HAS(PolicyError(b), "tensor 'sparse.2.weight' holds NaN at element 17");
}

TEST_F(BadBlob, NonFiniteF16WeightsAreRejected) {
  const Bytes f16 = ReadBytes(testing::Fixture("small_two_camera_f16.hblob"));
  ASSERT_FALSE(f16.empty());
  Bytes nan = f16;
  Put<uint16_t>(nan, DataAt(nan, "action.1.weight") + 2 * 40, 0x7E00);  // quiet NaN
  Reseal(nan);
  EXPECT_HAS(PolicyError(nan), "tensor 'action.1.weight' holds NaN at element 40");
  Bytes inf = f16;
  Put<uint16_t>(inf, DataAt(inf, "lstm.1.weight_hh") + 2 * 5, 0xFC00);  // -Inf
  Reseal(inf);
  EXPECT_HAS(PolicyError(inf), "tensor 'lstm.1.weight_hh' holds Inf at element 5");
  Bytes largest = f16;  // 65504, the largest finite half, loads
  Put<uint16_t>(largest, DataAt(largest, "lstm.1.weight_hh") + 2 * 5, 0x7BFF);
  Reseal(largest);
  std::unique_ptr<Policy> p;
  const Status s = Policy::Load(WriteTemp(largest), {}, &p);
  EXPECT_TRUE(s.ok()) << s.message();
}

TEST_F(BadBlob, Int8ScalesMustBePositiveAndBounded) {
  const Bytes int8 = ReadBytes(testing::Fixture("small_two_camera_int8.hblob"));
  ASSERT_FALSE(int8.empty());
  // lstm.0.weight_ih joins weight_hh in rows of 109: scales up to
  // FLT_MAX / (127 * 255 * 109) = 9.64e31.
  ExpectRowScalesRefused(
      int8, "lstm.0.weight_ih",
      {{3e38f,
        "tensor 'lstm.0.weight_ih' has scale 3e+38 at row 2; int8 scales must be in (0, "
        "9.64e+31] (FLT_MAX / (127 * 255 * 109 columns))"},
       {1e32f, "has scale 1e+32 at row 2"},
       {0.f, "has scale 0 at row 2"},
       {-1.f, "has scale -1 at row 2"},
       {std::nanf(""), "has scale nan at row 2"},
       {INFINITY, "has scale inf at row 2"}});
  Bytes conv = int8;  // a conv's columns are channels * kernel * kernel: 3 * 7 * 7
  Put<float>(conv, DataAt(conv, "encoder0.trunk.conv1.weight", true), 3e38f);
  Reseal(conv);
  EXPECT_HAS(PolicyError(conv), "(127 * 255 * 147 columns)");
  Bytes halves = int8;  // the two halves of an int8 LSTM row share one scale
  Put<float>(halves, DataAt(halves, "lstm.1.weight_hh", true) + 4 * 3, 0.5f);
  Reseal(halves);
  EXPECT_HAS(PolicyError(halves),
             "LSTM 'lstm.1': int8 weight_ih and weight_hh scales differ at row 3");
}

TEST_F(BadBlob, Int16StemScalesMustBePositiveAndBounded) {
  const Bytes int16 = ReadBytes(testing::Fixture("small_two_camera_int16.hblob"));
  ASSERT_FALSE(int16.empty());
  // The stem's rows are 3 * 7 * 7 columns: scales up to FLT_MAX / (32767 * 255 * 147).
  ExpectRowScalesRefused(
      int16, "encoder0.trunk.conv1.weight",
      {{3e38f,
        "tensor 'encoder0.trunk.conv1.weight' has scale 3e+38 at row 2; int16 scales must be in "
        "(0, 2.77e+29] (FLT_MAX / (32767 * 255 * 147 columns))"},
       {0.f, "has scale 0 at row 2"},
       {-1.f, "has scale -1 at row 2"},
       {std::nanf(""), "has scale nan at row 2"}});
}

TEST_F(BadBlob, BadConfigJsonNamesTheField) {
  Bytes b = good_;
  testing::EditConfig(b, "\"lstm_hidden\": 400", "\"lstm_hidden\": -40");
  EXPECT_HAS(PolicyError(b), "config field 'lstm_hidden' must be an integer");
}

TEST_F(BadBlob, RandomCorruptionNeverCrashes) {
  // Flip bytes in the header and table, re-sealing the checksum half of the
  // time so the structural checks are exercised, and truncate at random.
  std::mt19937 rng(42);
  const size_t meta_end = Get<uint64_t>(good_, blob::kOffDataOffset);
  int rejected = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Bytes b = good_;
    for (int k = 0; k < 1 + static_cast<int>(rng() % 4); ++k)
      b[rng() % meta_end] ^= uint8_t(1 + rng() % 255);
    if (trial % 3 == 2) b.resize(rng() % b.size());
    if (trial % 2 == 0 && b.size() >= blob::kHeaderSize) Reseal(b);
    std::unique_ptr<Blob> blob;
    const Status s = Blob::FromMemory(b.data(), b.size(), &blob);
    if (!s.ok()) {
      ++rejected;
      EXPECT_FALSE(s.message().empty());
    }
  }
  EXPECT_GT(rejected, 200);
}

}  // namespace
}  // namespace hydra
