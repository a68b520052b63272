// The step program: the HYDRA forward pass unrolled at load into a flat list
// of ops over numbered buffers. Buffer lifetimes (for the arena planner) are
// the op index ranges that touch them, so the plan and the execution come
// from the same list.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "hydra/blob.h"
#include "hydra/model_config.h"
#include "kernels/kernels.h"

namespace hydra {

// Where a float vector lives: an arena buffer + offset, or the LSTM h state.
struct Slot {
  static constexpr int kNone = -1;
  static constexpr int kLstmH = -2;  // offset indexes the Policy's h state
  int buffer = kNone;
  int offset = 0;  // in floats
  bool valid() const { return buffer != kNone; }
};

enum class OpKind {
  kPreprocess,      // camera frame -> HWC float (OpenCV)
  kConv,            // conv + bias [+ residual] [+ ReLU]
  kMaxPool,         // 3x3 / 2, pad 1
  kSpatialSoftmax,  // -> 2K keypoint coordinates
  kLowDim,          // copy a low-dim input into x_t (finite check)
  kLstm,            // one LSTM layer step
  kLinear,          // y = W x + b, then activation
  kGmmSelect,       // action = mean of the highest-logit component
  kWaypoint,        // unnormalize, renormalize the quaternion
};

enum class Activation { kNone, kRelu, kTanh };

struct Op {
  OpKind kind = OpKind::kLinear;
  int stage = 0;  // index into Program::stage_names
  Slot in, residual, out, scratch, scratch2;
  Slot quant_scratch;  // int8 ops: the quantized input (bytes)
  ConvShape conv{};
  Activation act = Activation::kNone;
  // linear / LSTM: weight rows and columns; spatial softmax: rows = keypoints
  int rows = 0, cols = 0;
  // Weights: exactly one of f32, int8 (per-row scales) or f16 (linear only).
  const float* weight = nullptr;
  const int8_t* qweight = nullptr;
  const uint16_t* hweight = nullptr;
  const float* weight_scale = nullptr;
  const int32_t* row_sums = nullptr;  // int8 linear: sum of each weight row
  bool unsigned_input = false;        // int8 linear: the input follows a ReLU
  const float* bias = nullptr;
  const float* aux = nullptr;  // waypoint std
  int index = 0;               // camera, low-dim input, LSTM layer or (max pool) images
  int height = 0, width = 0, channels = 0;  // maxpool / softmax input
};

struct Program {
  std::vector<Op> ops;
  std::vector<size_t> buffer_floats;  // size of each arena buffer
  std::vector<std::string> stage_names;
  Slot x;  // the step input x_t
  Slot action, mode_logits, waypoint, gmm_means, gmm_logits;
  size_t weight_bytes = 0;
  std::deque<std::vector<int32_t>> row_sums;  // storage for Op::row_sums
};

// Builds the program for `config`, taking weights from `blob`, with scratch
// for `workers` threads. Every tensor the config needs must be present with
// the exact shape and finite; weight matrices may be f32 or int8 (per-row
// scales), everything else f32. A tensor the config does not use is an
// error too (naming it).
Status BuildProgram(const ModelConfig& config, const Blob& blob, Program* program);

}  // namespace hydra
