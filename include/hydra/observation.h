// Observation: the raw inputs of one control tick, as non-owning views.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hydra/export.h"
#include "hydra/model_config.h"
#include "hydra/status.h"

namespace hydra {

// A frame's pixel layout, named as ROS's sensor_msgs/Image encodings.
// kConfigured: 3 channels in the order the model config declares for the
// camera (frame_channels), the default. The others say the order
// themselves; the alpha of rgba8/bgra8 is dropped. Every model reads colour,
// so mono8 frames are refused by name.
enum class PixelEncoding { kConfigured, kRgb8, kBgr8, kRgba8, kBgra8, kMono8 };

// "configured", "rgb8", "bgr8", "rgba8", "bgra8", "mono8".
HYDRA_API const char* PixelEncodingName(PixelEncoding encoding);
// The encoding of a name above; kInvalidArgument listing them otherwise.
HYDRA_API Status ParsePixelEncoding(std::string_view name, PixelEncoding* out);
// Bytes per pixel: 3, 3, 3, 4, 4, 1.
HYDRA_API int PixelEncodingChannels(PixelEncoding encoding);

// A camera frame: uint8, height x width x channels, rows `row_stride` bytes
// apart (0 = tightly packed); `channels` must be the encoding's. Height and
// width are the camera's native size (config); the runtime crops and
// converts to the model's channel order.
struct ImageView {
  const uint8_t* data = nullptr;
  int height = 0;
  int width = 0;
  int channels = 3;
  size_t row_stride = 0;
  PixelEncoding encoding = PixelEncoding::kConfigured;
};

// Inputs indexed like ModelConfig::cameras and ModelConfig::low_dim (look
// the indices up once with Policy::CameraIndex / LowDimIndex).
struct Observation {
  std::array<ImageView, kMaxCameras> images{};
  std::array<const float*, kMaxLowDim> low_dim{};
  std::array<int, kMaxLowDim> low_dim_size{};  // number of floats given
};

}  // namespace hydra
