// Reference files whose metadata JSON (ticks, resets, inputs, outputs)
// disagrees with their tensors or the policy: each is a named error.
#include <gtest/gtest.h>

#include "app/reference_inputs.h"
#include "blob_bytes.h"
#include "fixture_path.h"
#include "hydra/policy.h"

namespace hydra {
namespace {

using testing::Bytes;

class BadReference : public ::testing::Test {
 protected:
  void SetUp() override {
    const Status s = Policy::Load(testing::Fixture("low_dim.hblob"), {}, &policy_);
    ASSERT_TRUE(s.ok()) << s.message();
    good_ = testing::ReadBytes(testing::Fixture("low_dim.href"));
    ASSERT_FALSE(good_.empty());
  }
  Status Open(const Bytes& b) {
    const std::string path = testing::TempPath(".href");
    testing::WriteBytes(path, b);
    std::unique_ptr<tools::ReferenceInputs> ref;
    return tools::ReferenceInputs::Open(path, policy_->config(), &ref);
  }
  // The error after replacing `from` by `to` in the metadata (CRC re-sealed).
  std::string EditError(const std::string& from, const std::string& to) {
    Bytes b = good_;
    testing::EditConfig(b, from, to);
    const Status s = Open(b);
    EXPECT_FALSE(s.ok()) << from << " -> " << to;
    EXPECT_EQ(s.code(), StatusCode::kCorrupt) << s.message();
    return s.message();
  }
  std::unique_ptr<Policy> policy_;
  Bytes good_;
};

#define EXPECT_HAS(haystack, needle)                           \
  do {                                                         \
    const std::string text_ = (haystack);                      \
    EXPECT_NE(text_.find(needle), std::string::npos) << text_; \
  } while (0)

TEST_F(BadReference, GoodReferenceOpens) {
  const Status s = Open(good_);
  EXPECT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(testing::ConfigText(good_),
            R"({"format": "hydra-reference", "inputs": ["ee_orientation", "ee_position", )"
            R"("gripper_pos", "object"], "outputs": ["action", "mode_logits", "waypoint"], )"
            R"("reset_every": 10, "resets": [0, 10, 20], "source": "random inputs, seed 5", )"
            R"("ticks": 24})");
}

TEST_F(BadReference, TicksMustMatchTheTensors) {
  EXPECT_HAS(EditError("\"ticks\": 24", "\"ticks\": 25"),
             "reference metadata 'ticks' must be 24, the tensors' first dimension");
  EXPECT_HAS(EditError("\"ticks\": 24}", "\"ticks\":2.4}"), "'ticks' must be 24");
  EXPECT_HAS(EditError("\"ticks\": 24", "\"tickz\": 24"), "has an unknown key 'tickz'");
}

TEST_F(BadReference, ResetsMustBeThePolicysResetTicks) {
  EXPECT_HAS(EditError("[0, 10, 20]", "[0, 11, 20]"), "'resets' entry 1 must be tick 10");
  EXPECT_HAS(EditError("[0, 10, 20]", "[0, 20, 10]"), "'resets' entry 1 must be tick 10");
  EXPECT_HAS(EditError("[0, 10, 20]", "[0, 10, 30]"), "'resets' entry 2 must be tick 20");
  EXPECT_HAS(EditError("[0, 10, 20]", "[0, 10]    "),
             "'resets' must list the 3 reset ticks 0, 10, ... below 24");
  EXPECT_HAS(EditError("\"reset_every\": 10", "\"reset_every\": 12"),
             "'reset_every' must be the policy's 10");
}

TEST_F(BadReference, InputsMustBeThePolicysInputs) {
  EXPECT_HAS(EditError("\"object\"]", "\"objecu\"]"),
             "'inputs' [ee_orientation, ee_position, gripper_pos, objecu] are not the policy's "
             "inputs [ee_orientation, ee_position, gripper_pos, object]");
  EXPECT_HAS(
      EditError("\"ee_orientation\", \"ee_position\"", "\"ee_position\", \"ee_orientation\""),
      "'inputs' is not sorted or repeats 'ee_orientation'");
  EXPECT_HAS(
      EditError("\"ee_orientation\", \"ee_position\"", "\"ee_position\", \"ee_position\"   "),
      "'inputs' is not sorted or repeats 'ee_position'");
}

TEST_F(BadReference, OutputsMustBeTheRecordedTensors) {
  EXPECT_HAS(EditError("\"waypoint\"]", "\"waypoinu\"]"),
             "'outputs' names an unknown output 'waypoinu'");
  EXPECT_HAS(EditError("\"mode_logits\", \"waypoint\"]", "\"mode_logits\"]            "),
             "does not list tensor 'out.waypoint'");
  EXPECT_HAS(EditError("[\"action\", \"mode_logits\"", "[\"action\", \"gmm_logits\" "),
             "'outputs' lists 'gmm_logits' but there is no tensor 'out.gmm_logits'");
}

TEST_F(BadReference, SourceMustBeAString) {
  EXPECT_HAS(EditError("\"random inputs, seed 5\"", "[                     ]"),
             "'source' must be a string");
}

// A flip of any bit of the metadata, CRC re-sealed: a named error, unless it
// only changes the free-text "source" (or its flip stays a valid string).
TEST_F(BadReference, EveryMetadataBitFlipIsNamedOrOnlyTouchesTheSource) {
  const std::string meta = testing::ConfigText(good_);
  const size_t begin = testing::Get<uint64_t>(good_, blob::kOffConfigOffset);
  const size_t source = meta.find("random inputs, seed 5");
  ASSERT_NE(source, std::string::npos);
  const size_t source_end = source + std::string("random inputs, seed 5").size();
  int named = 0, loaded = 0;
  for (size_t i = 0; i < meta.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes b = good_;
      b[begin + i] ^= static_cast<uint8_t>(1u << bit);
      testing::Reseal(b);
      const Status s = Open(b);
      if (s.ok()) {
        ++loaded;
        EXPECT_TRUE(i >= source && i < source_end)
            << "flip of bit " << bit << " at metadata byte " << i << " ('" << meta[i]
            << "') loaded silently: " << testing::ConfigText(b);
      } else {
        ++named;
        EXPECT_FALSE(s.message().empty());
      }
    }
  }
  EXPECT_EQ(named + loaded, static_cast<int>(8 * meta.size()));
  EXPECT_LE(loaded, static_cast<int>(8 * (source_end - source)));
  EXPECT_GT(named, static_cast<int>(7 * meta.size()));
}

}  // namespace
}  // namespace hydra
