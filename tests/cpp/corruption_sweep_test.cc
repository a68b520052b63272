// Corruption sweep: systematically damaged copies of a small blob, its
// reference file and a scene file. Every damaged copy must give a non-OK
// Status with a message (a named error) and the process must survive; the
// only copies allowed to load are those a file without a checksum cannot tell
// from a real one (a changed value in a scene, a re-sealed change to a JSON
// value), and the test checks that is all they are.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <functional>

#include "app/reference_inputs.h"
#include "blob_bytes.h"
#include "fixture_path.h"
#include "hydra/policy.h"
#include "hydra/scene.h"

namespace hydra {
namespace {

using testing::Bytes;
using testing::Get;

struct Tally {
  int named = 0;   // refused with a message
  int loaded = 0;  // accepted
  int total() const { return named + loaded; }
};

void Count(const Status& s, Tally* t) {
  if (s.ok()) {
    ++t->loaded;
  } else {
    EXPECT_FALSE(s.message().empty()) << "an error without a message";
    ++t->named;
  }
}

void Report(const char* what, const Tally& t) {
  std::printf("%-44s %6d damaged: %6d named errors, %4d loaded\n", what, t.total(), t.named,
              t.loaded);
}

// Bytes of a JSON text that lie inside a value (a number, or a string that is
// not an object key): a change there keeps the document's structure.
std::vector<bool> ValueBytes(const std::string& json) {
  std::vector<bool> value(json.size(), false);
  for (size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (c == '"') {
      size_t end = i + 1;
      while (end < json.size() && json[end] != '"') end += json[end] == '\\' ? 2 : 1;
      size_t next = end + 1;
      while (next < json.size() && json[next] == ' ') ++next;
      const bool key = next < json.size() && json[next] == ':';
      for (size_t k = i + 1; k < end && k < json.size(); ++k) value[k] = !key;
      i = end;
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      for (; i < json.size() && std::strchr("+-.0123456789eE", json[i]) != nullptr; ++i)
        value[i] = true;
      --i;
    }
  }
  return value;
}

// Damage to a file in the blob container (a policy or a reference file),
// judged by `open` on the damaged bytes.
class ContainerSweep {
 public:
  ContainerSweep(Bytes good, std::function<Status(const Bytes&)> open)
      : good_(std::move(good)), open_(std::move(open)) {
    json_begin_ = Get<uint64_t>(good_, blob::kOffConfigOffset);
    json_end_ = json_begin_ + Get<uint64_t>(good_, blob::kOffConfigSize);
    meta_end_ = Get<uint64_t>(good_, blob::kOffDataOffset);
    value_ = ValueBytes(testing::ConfigText(good_));
  }

  // Every cut from 0 bytes through the end of the table; with `claim`, the
  // header also claims the cut length and the CRC is re-sealed.
  Tally Truncations(bool claim) const {
    Tally t;
    for (size_t n = 0; n <= meta_end_; ++n) {
      Bytes b(good_.begin(), good_.begin() + n);
      if (claim && n >= blob::kHeaderSize) {
        testing::Put<uint64_t>(b, blob::kOffFileSize, n);
        testing::Reseal(b);
      }
      Count(open_(b), &t);
    }
    EXPECT_EQ(t.loaded, 0);
    return t;
  }

  // One bit of every header, JSON and table byte (and the padding between
  // them), CRC left as is: the checksum, or for the header the field checks,
  // must catch each one.
  Tally MetadataFlips() const {
    Tally t;
    ForEachFlip(0, meta_end_, false, [&](size_t, const Status& s) { Count(s, &t); });
    EXPECT_EQ(t.loaded, 0);
    return t;
  }

  // Every bit of every header and table byte (and the padding after the
  // table) with the CRC re-sealed, so each flip reaches the structural checks.
  Tally ResealedHeaderAndTableFlips() const {
    Tally t;
    ForEachFlip(0, blob::kHeaderSize, true, [&](size_t, const Status& s) { Count(s, &t); });
    ForEachFlip(Get<uint64_t>(good_, blob::kOffTableOffset), meta_end_, true,
                [&](size_t, const Status& s) { Count(s, &t); });
    EXPECT_EQ(t.loaded, 0);
    return t;
  }

  // Every bit of every JSON byte with the CRC re-sealed: a flip loads only
  // if it is inside a value (and `loadable` allows that value's byte).
  Tally ResealedJsonFlips(const std::function<bool(size_t)>& loadable) const {
    Tally t;
    ForEachFlip(json_begin_, json_end_, true, [&](size_t at, const Status& s) {
      Count(s, &t);
      const size_t i = at - json_begin_;
      if (s.ok()) {
        EXPECT_TRUE(value_[i] && loadable(i))
            << "a re-sealed flip at JSON byte " << i << " ('"
            << testing::ConfigText(good_).substr(i, 12) << "...') loaded";
      }
    });
    return t;
  }

  // One flip in each of `samples` data bytes spread over the data section, CRC
  // left as is.
  Tally DataFlips(int samples) const {
    Tally t;
    const size_t span = good_.size() - meta_end_;
    for (int k = 0; k < samples; ++k) {
      Bytes b = good_;
      b[meta_end_ + span * k / samples] ^= static_cast<uint8_t>(1u << (k % 8));
      Count(open_(b), &t);
    }
    EXPECT_EQ(t.loaded, 0);
    return t;
  }

 private:
  void ForEachFlip(size_t begin, size_t end, bool reseal,
                   const std::function<void(size_t, const Status&)>& judge) const {
    for (size_t at = begin; at < end; ++at) {
      for (int k = 0; k < (reseal ? 8 : 1); ++k) {
        const int bit = reseal ? k : static_cast<int>(at % 8);
        Bytes b = good_;
        b[at] ^= static_cast<uint8_t>(1u << bit);
        if (reseal && (at < blob::kOffChecksum || at >= blob::kOffChecksum + 4)) testing::Reseal(b);
        judge(at, open_(b));
      }
    }
  }

  Bytes good_;
  std::function<Status(const Bytes&)> open_;
  size_t json_begin_ = 0, json_end_ = 0, meta_end_ = 0;
  std::vector<bool> value_;
};

Status OpenPolicy(const std::string& path, const Bytes& b) {
  testing::WriteBytes(path, b);
  std::unique_ptr<Policy> p;
  return Policy::Load(path, {}, &p);
}

TEST(CorruptionSweep, Blob) {
  const Bytes good = testing::ReadBytes(testing::Fixture("tiny.hblob"));
  ASSERT_GT(good.size(), 0u);
  ASSERT_LT(good.size(), 16384u);  // the sweep loads ~30,000 copies
  const std::string path = testing::TempPath(".hblob");
  ASSERT_TRUE(OpenPolicy(path, good).ok());
  const ContainerSweep sweep(good, [&](const Bytes& b) { return OpenPolicy(path, b); });
  Report("blob: truncations", sweep.Truncations(false));
  Report("blob: truncations, header claims the cut", sweep.Truncations(true));
  Report("blob: header/config/table bit flips", sweep.MetadataFlips());
  Report("blob: header/table bit flips, re-sealed", sweep.ResealedHeaderAndTableFlips());
  Report("blob: data flips", sweep.DataFlips(512));
  // A re-sealed config is a well-formed file: a changed number or name may
  // be a different valid policy, which a loader cannot tell from damage.
  const Tally config = sweep.ResealedJsonFlips([](size_t) { return true; });
  Report("blob: config bit flips, re-sealed", config);
  EXPECT_GT(config.named, config.loaded);
}

TEST(CorruptionSweep, ReferenceFile) {
  std::unique_ptr<Policy> policy;
  ASSERT_TRUE(Policy::Load(testing::Fixture("tiny.hblob"), {}, &policy).ok());
  const Bytes good = testing::ReadBytes(testing::Fixture("tiny.href"));
  ASSERT_GT(good.size(), 0u);
  const std::string path = testing::TempPath(".href");
  auto open = [&](const Bytes& b) {
    testing::WriteBytes(path, b);
    std::unique_ptr<tools::ReferenceInputs> ref;
    return tools::ReferenceInputs::Open(path, policy->config(), &ref);
  };
  ASSERT_TRUE(open(good).ok());
  const ContainerSweep sweep(good, open);
  Report("reference: truncations", sweep.Truncations(false));
  Report("reference: truncations, header claims the cut", sweep.Truncations(true));
  Report("reference: header/metadata/table bit flips", sweep.MetadataFlips());
  Report("reference: header/table bit flips, re-sealed", sweep.ResealedHeaderAndTableFlips());
  Report("reference: data flips", sweep.DataFlips(256));
  // Every metadata field is checked against the tensors and the policy; only
  // the free-text "source" may change.
  const std::string meta = testing::ConfigText(good);
  const size_t source = meta.find("\"source\": \"") + 11, source_end = meta.find('"', source);
  const Tally flips =
      sweep.ResealedJsonFlips([&](size_t i) { return i >= source && i < source_end; });
  Report("reference: metadata bit flips, re-sealed", flips);
  EXPECT_LE(flips.loaded, static_cast<int>(8 * (source_end - source)));
}

// No checksum: a flip in a number or a name is a different valid scene.
// Everything else, and every truncation, is a named error.
TEST(CorruptionSweep, SceneFile) {
  const std::string good = R"({"workspace": {"min": [-0.5, -0.5, 0], "max": [0.5, 0.5, 1]}, )"
                           R"("gripper": [{"name": "palm", "shape": "box", "size": [0.08, 0.2, )"
                           R"(0.05]}, {"name": "finger", "shape": "capsule", "radius": 0.01, )"
                           R"("length": 0.04, "pose": {"position": [0, 0, -0.05], "quat_xyzw": )"
                           R"([0, 0, 0, 1]}}], "obstacles": [{"name": "ball", "shape": "sphere", )"
                           R"("radius": 0.05}, {"name": "can", "shape": "cylinder", "radius": )"
                           R"(0.03, "length": 0.1}, {"name": "rock", "shape": "convex", )"
                           R"("points": [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]}]})";
  Scene scene;
  ASSERT_TRUE(ParseScene(good, &scene).ok());
  Tally cuts;
  for (size_t n = 0; n < good.size(); ++n) Count(ParseScene(good.substr(0, n), &scene), &cuts);
  EXPECT_EQ(cuts.loaded, 0);
  Report("scene: truncations", cuts);
  const std::vector<bool> value = ValueBytes(good);
  Tally flips;
  for (size_t i = 0; i < good.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      std::string bad = good;
      bad[i] = static_cast<char>(bad[i] ^ (1 << bit));
      const Status s = ParseScene(bad, &scene);
      Count(s, &flips);
      if (s.ok()) {
        EXPECT_TRUE(value[i]) << "flip at byte " << i << " loaded: " << bad;
      }
    }
  }
  Report("scene: bit flips", flips);
  EXPECT_GT(flips.named, 3 * flips.loaded);
}

}  // namespace
}  // namespace hydra
