// ModelConfig: the policy layout stored as JSON in every blob (twin of
// models/config.py). The runtime knows the HYDRA architecture; this struct
// picks its variant: cameras, trunk sharing, image scale, keypoints, LSTM,
// heads, and the normalization that keeps its inputs and outputs in robot units.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "hydra/export.h"
#include "hydra/status.h"

namespace hydra {

constexpr int kMaxCameras = 4;
constexpr int kMaxLowDim = 16;

struct CameraConfig {
  std::string name;
  int height = 0, width = 0;            // raw frame size (uint8 HxWx3)
  int crop_height = 0, crop_width = 0;  // center crop fed to the trunk (of the resized frame)
  bool swap_channels = false;           // frame order (rgb/bgr) differs from model order
  bool frame_bgr = false;               // frame_channels is "bgr"
  bool model_bgr = false;               // model_channels is "bgr"
  // Optional "resize": {"height", "width", "interpolation"}: the frame is
  // resized to the model's resize_height x resize_width (0: no resize) before
  // the crop, bilinearly ("linear", half-pixel centres, no antialiasing) or by
  // box averages ("area", integer downscales only).
  int resize_height = 0, resize_width = 0;
  bool resize_area = false;
  int scaled_height() const { return resize_height > 0 ? resize_height : height; }
  int scaled_width() const { return resize_width > 0 ? resize_width : width; }
  int crop_top() const { return (scaled_height() - crop_height) / 2; }
  int crop_left() const { return (scaled_width() - crop_width) / 2; }
};

// An elementwise affine map between robot units and the network's normalized
// units, robomimic's convention: normalized = (raw - offset) / scale, raw =
// scale * normalized + offset. Every scale is finite and > 0, every offset
// finite. Empty: the identity.
struct AffineMap {
  std::vector<float> offset, scale;
  bool empty() const { return offset.empty(); }
};

struct LowDimConfig {
  std::string name;
  int dim = 0;
  AffineMap normalization;  // the step normalizes the input before x_t
};

struct HYDRA_API ModelConfig {
  std::vector<CameraConfig> cameras;
  std::vector<LowDimConfig> low_dim;
  std::vector<std::string> feature_order;  // concat order of x_t
  bool shared_trunk = true;
  float image_scale = 1.f;
  int num_keypoints = 32;
  float keypoint_temperature = 1.f;
  int keypoint_feature_dim = 0;  // > 0: Linear + ReLU after SpatialSoftmax
  int lstm_layers = 2;
  int lstm_hidden = 1000;
  int post_lstm_dim = 0;  // > 0: Linear after the LSTM
  int action_dim = 7;
  std::vector<int> action_hidden;
  bool gmm = false;
  int gmm_modes = 5;
  bool has_mode_head = false;
  std::vector<int> mode_hidden;
  bool has_sparse_head = false;
  std::vector<int> sparse_hidden;
  bool waypoint_gripper = false;
  int reset_every = 10;
  // Unnormalization of the outputs (action_dim and waypoint_dim values).
  // action_normalization applies to the action and to every GMM mean; an
  // empty waypoint_normalization is read from the tensors waypoint.mean /
  // waypoint.std in blobs written before the config held it.
  AffineMap action_normalization;
  AffineMap waypoint_normalization;

  int camera_feature_dim() const {
    return keypoint_feature_dim > 0 ? keypoint_feature_dim : 2 * num_keypoints;
  }
  int input_dim() const;
  int embed_dim() const { return post_lstm_dim > 0 ? post_lstm_dim : lstm_hidden; }
  int waypoint_dim() const { return waypoint_gripper ? 8 : 7; }
  int num_trunks() const { return cameras.empty() ? 0 : (shared_trunk ? 1 : int(cameras.size())); }

  // Parses and validates; errors name the field ("config field 'lstm_hidden' ...").
  static Status FromJson(std::string_view json, ModelConfig* out);
};

}  // namespace hydra
