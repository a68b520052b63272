// Camera frames in every PixelEncoding give the policy exactly what the
// configured-order frame gives it (bitwise); mono8 and bad channel counts are
// refused by name; the input specs report the encoding and the crop.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "fixture_path.h"
#include "hydra/policy.h"

namespace hydra {
namespace {

constexpr int kH = 48, kW = 64;  // small_two_camera: image (rgb frames), ego_image (bgr frames)

std::vector<uint8_t> Frame(uint32_t seed) {
  std::vector<uint8_t> f(kH * kW * 3);
  for (uint8_t& v : f) v = static_cast<uint8_t>((seed = seed * 1664525u + 1013904223u) >> 24);
  return f;
}

// `rgb` (3 bytes a pixel, r g b) in `encoding`'s layout; alpha 255 - r.
std::vector<uint8_t> Encode(const std::vector<uint8_t>& rgb, PixelEncoding encoding) {
  const int c = PixelEncodingChannels(encoding);
  const bool bgr = encoding == PixelEncoding::kBgr8 || encoding == PixelEncoding::kBgra8;
  std::vector<uint8_t> out(static_cast<size_t>(kH) * kW * c);
  for (int p = 0; p < kH * kW; ++p) {
    for (int k = 0; k < 3; ++k) out[p * c + k] = rgb[p * 3 + (bgr ? 2 - k : k)];
    if (c == 4) out[p * c + 3] = static_cast<uint8_t>(255 - rgb[p * 3]);
  }
  return out;
}

class FrameEncoding : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(Policy::Load(testing::Fixture("small_two_camera.hblob"), {}, &policy_).ok());
  }

  // Steps a fresh state on camera frames `image` and `ego` (views given).
  Status Step(const ImageView& image, const ImageView& ego, PolicyOutput* out) {
    policy_->Reset();
    InputMap in;
    in.SetImage("image", image);
    in.SetImage("ego_image", ego);
    in.SetLowDim("ee_position", position_, 3);
    in.SetLowDim("ee_orientation", quat_, 4);
    in.SetLowDim("gripper_pos", &gripper_, 1);
    return policy_->Step(in, out);
  }

  std::unique_ptr<Policy> policy_;
  const float position_[3] = {0.1f, 0.2f, 0.3f};
  const float quat_[4] = {0.f, 0.f, 0.f, 1.f};
  const float gripper_ = 0.5f;
};

TEST_F(FrameEncoding, EveryColourEncodingMatchesTheConfiguredFrameBitwise) {
  // The scene in r g b; `image` is configured rgb, `ego_image` bgr.
  const std::vector<uint8_t> scene_a = Frame(1), scene_b = Frame(2);
  const std::vector<uint8_t> image = Encode(scene_a, PixelEncoding::kRgb8);
  const std::vector<uint8_t> ego = Encode(scene_b, PixelEncoding::kBgr8);
  PolicyOutput want;
  ASSERT_TRUE(Step({image.data(), kH, kW, 3, 0}, {ego.data(), kH, kW, 3, 0}, &want).ok());
  for (PixelEncoding e :
       {PixelEncoding::kRgb8, PixelEncoding::kBgr8, PixelEncoding::kRgba8, PixelEncoding::kBgra8}) {
    const std::vector<uint8_t> a = Encode(scene_a, e), b = Encode(scene_b, e);
    const int c = PixelEncodingChannels(e);
    PolicyOutput got;
    const Status s = Step({a.data(), kH, kW, c, 0, e}, {b.data(), kH, kW, c, 0, e}, &got);
    ASSERT_TRUE(s.ok()) << PixelEncodingName(e) << ": " << s.message();
    for (int i = 0; i < 7; ++i) EXPECT_EQ(got.action[i], want.action[i]) << PixelEncodingName(e);
    for (int i = 0; i < 2; ++i) EXPECT_EQ(got.mode_logits[i], want.mode_logits[i]);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(got.waypoint_position[i], want.waypoint_position[i]);
  }
}

TEST_F(FrameEncoding, Mono8AndWrongChannelCountsAreRefusedByName) {
  const std::vector<uint8_t> frame = Frame(3);
  PolicyOutput out;
  Status s =
      Step({frame.data(), kH, kW, 1, 0, PixelEncoding::kMono8}, {frame.data(), kH, kW, 3, 0}, &out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "camera 'image': mono8 frames cannot feed this model, which reads BGR (send rgb8, "
            "bgr8, rgba8 or bgra8)");
  s = Step({frame.data(), kH, kW, 3, 0, PixelEncoding::kRgba8}, {frame.data(), kH, kW, 3, 0}, &out);
  EXPECT_EQ(s.message(), "camera 'image': frame is 48x64x3, the policy expects 48x64x4 for rgba8");
  EXPECT_EQ(policy_->tick(), 0);
  PixelEncoding e;
  s = ParsePixelEncoding("yuv422", &e);
  EXPECT_EQ(s.message(),
            "unknown pixel encoding 'yuv422' (known: configured, rgb8, bgr8, rgba8, bgra8, mono8)");
  ASSERT_TRUE(ParsePixelEncoding("bgra8", &e).ok());
  EXPECT_EQ(e, PixelEncoding::kBgra8);
}

TEST_F(FrameEncoding, InputSpecsReportEncodingSizeAndCrop) {
  const std::vector<InputSpec>& in = policy_->inputs();
  ASSERT_EQ(in.size(), 5u);
  EXPECT_EQ(in[0].encoding, "rgb8");
  EXPECT_EQ(in[1].encoding, "bgr8");
  EXPECT_EQ(in[0].shape, (std::vector<int>{48, 64, 3}));
  EXPECT_EQ(in[0].crop_height, 40);
  EXPECT_EQ(in[0].crop_width, 56);
  EXPECT_EQ(in[2].encoding, "");
  EXPECT_EQ(in[2].crop_height, 0);
}

}  // namespace
}  // namespace hydra
