// Observation: the raw inputs of one control tick, as non-owning views.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hydra/model_config.h"

namespace hydra {

// A camera frame: uint8, height x width x channels, rows `row_stride` bytes
// apart (0 = tightly packed). Channel order is the camera's, as declared in
// the model config (frame_channels); the runtime converts.
struct ImageView {
  const uint8_t* data = nullptr;
  int height = 0;
  int width = 0;
  int channels = 3;
  size_t row_stride = 0;
};

// Inputs indexed like ModelConfig::cameras and ModelConfig::low_dim (look
// the indices up once with Policy::CameraIndex / LowDimIndex).
struct Observation {
  std::array<ImageView, kMaxCameras> images{};
  std::array<const float*, kMaxLowDim> low_dim{};
  std::array<int, kMaxLowDim> low_dim_size{};  // number of floats given
};

}  // namespace hydra
