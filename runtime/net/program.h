// The step program: the HYDRA forward pass unrolled at load into a flat list
// of ops over numbered buffers. Each op kind has its own parameters; buffer
// lifetimes (for the arena planner) are the op index ranges that touch them,
// so the plan and the execution come from the same list.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "hydra/blob.h"
#include "hydra/model_config.h"
#include "kernels/conv_shape.h"
#include "kernels/kernel_table.h"

namespace hydra {

// Where a float vector lives: an arena buffer + offset, or the LSTM h state.
struct Slot {
  static constexpr int kNone = -1;
  static constexpr int kLstmH = -2;  // offset indexes the Policy's h state
  int buffer = kNone;
  int offset = 0;  // in floats
  bool valid() const { return buffer != kNone; }
};

enum class Activation { kNone, kRelu, kTanh };

// A rows x cols weight matrix in exactly one stored precision, and its bias
// (an LSTM layer's joined [W_ih | W_hh] and b_ih + b_hh, packed at load).
struct Matrix {
  int rows = 0, cols = 0;
  const float* f32 = nullptr;
  const uint16_t* f16 = nullptr;  // IEEE half bit patterns
  const int8_t* i8 = nullptr;
  const float* scale = nullptr;       // int8: per row
  const int32_t* row_sums = nullptr;  // int8: sum of each row
  bool unsigned_input = false;        // int8: the input follows a ReLU
  Slot quant_scratch;                 // int8: the quantized input (bytes)
  const float* bias = nullptr;
};

// Camera frame -> crop, HWC float (OpenCV).
struct PreprocessOp {
  int camera = 0;
  Slot out, scratch;
  auto Slots() const { return std::array{out, scratch}; }
};

// Which kernel runs a conv, chosen at load; its weights are in that
// kernel's layout (kernels/packing/weight_packing.h).
enum class ConvKernel {
  kReferenceF32,    // canonical OIHW
  kDirectF32,       // blocked
  kWinogradF32,     // transformed (fast::WinogradWeights)
  kReferenceF16,    // canonical halves
  kFp16,            // blocked halves, the table's conv_f16
  kReferenceInt8,   // canonical int8
  kGemmInt8,        // [Cout][k][k][Cin4] int8
  kDirectInt8,      // int8 row quads or octets (the table's int8_direct_layout)
  kDirectInt7,      // the same for 7-bit weights, the table's conv_int8_direct7
  kReferenceBf16,   // canonical bf16
  kBf16,            // bf16 row pairs or quads (the table's bf16_layout), its conv_bf16
  kReferenceInt16,  // canonical int16 (a camera's pixels in)
  kInt16,           // int16 row pairs (PackConvRowPairs), the table's conv_int16
};
const char* ConvKernelName(ConvKernel kernel);

// conv + bias [+ residual] [+ ReLU] with f32, f16 (f16 compute), bf16 (bf16
// compute), int8 or int16 (per output channel `scale`) weights in `kernel`'s
// layout.
struct ConvOp {
  ConvShape shape{};
  ConvKernel kernel = ConvKernel::kReferenceF32;
  const float* weight = nullptr;
  const uint16_t* hweight = nullptr;
  const uint16_t* bweight = nullptr;  // bf16 bit patterns
  const int8_t* qweight = nullptr;
  const int16_t* i16weight = nullptr;
  const float* scale = nullptr;
  float pixel_scale = 0.f;  // int16: the input is pixels times this (image_scale)
  const float* bias = nullptr;
  bool relu = false;
  // scratch: int8, fast::ConvInt8ScratchBytes; f16 / bf16, the input rounded
  // to half / bf16; int16, the input's pixels (+ kInt16InputSlack);
  // Winograd, fast::WinogradScratchFloats per worker.
  Slot in, residual, out, scratch;
  auto Slots() const { return std::array{in, residual, out, scratch}; }
};

// 3x3 / 2, pad 1, over `images` NHWC maps.
struct MaxPoolOp {
  int images = 0, height = 0, width = 0, channels = 0;
  Slot in, out;
  auto Slots() const { return std::array{in, out}; }
};

// One image's [H, W, C] map -> 2K keypoint coordinates.
struct SpatialSoftmaxOp {
  int height = 0, width = 0, channels = 0, keypoints = 0;
  const float* weight = nullptr;  // [K, C]
  const float* bias = nullptr;
  Slot in, out, scratch;  // scratch: the fast kernel's logits
  auto Slots() const { return std::array{in, out, scratch}; }
};

// Copies a low-dim input (already checked finite) into x_t, normalized as
// (x - offset) / scale when it has a map (offset, scale: nullptr for none).
struct LowDimOp {
  int input = 0, dim = 0;
  const float* offset = nullptr;
  const float* scale = nullptr;
  Slot out;
  auto Slots() const { return std::array{out}; }
};

// One LSTM layer step: gates = W [x; h] + b, then the cell update of h, c.
struct LstmOp {
  int layer = 0, hidden = 0;
  Matrix w;
  Slot in, h, xh, gates;
  auto Slots() const { return std::array{in, h, xh, gates, w.quant_scratch}; }
};

// y = act(W x + b).
struct LinearOp {
  Matrix w;
  Activation act = Activation::kNone;
  Slot in, out;
  auto Slots() const { return std::array{in, out, w.quant_scratch}; }
};

// action = mean of the highest-logit GMM component.
struct GmmSelectOp {
  int modes = 0, action_dim = 0;
  Slot means, logits, out;
  auto Slots() const { return std::array{means, logits, out}; }
};

// An output into robot units: out = scale * in + offset, per element of a
// `dim` vector, over `repeat` consecutive vectors (the GMM means).
struct AffineOp {
  int dim = 0, repeat = 1;
  const float* offset = nullptr;
  const float* scale = nullptr;
  Slot in, out;
  auto Slots() const { return std::array{in, out}; }
};

// Copies the waypoint and renormalizes its quaternion (dims 3..6).
struct WaypointOp {
  int dim = 0;
  Slot in, out;
  auto Slots() const { return std::array{in, out}; }
};

struct Op {
  int stage = 0;  // index into Program::stage_names
  std::variant<PreprocessOp, ConvOp, MaxPoolOp, SpatialSoftmaxOp, LowDimOp, LstmOp, LinearOp,
               GmmSelectOp, AffineOp, WaypointOp>
      params;
};

// The weights the kernels read in another layout than the blob's, packed at
// load into one buffer of whole 2 MiB pages (transparent huge pages where
// the kernel offers them: one fault per 2 MiB while packing, fewer TLB
// misses while stepping): blocked and Winograd-transformed convs, int8 conv
// layouts and row sums, joined LSTM gates.
class PackedWeights {
 public:
  PackedWeights() = default;
  explicit PackedWeights(size_t bytes);  // mapped, not yet touched
  PackedWeights(PackedWeights&& other) noexcept;
  PackedWeights& operator=(PackedWeights&& other) noexcept;
  ~PackedWeights();
  uint8_t* data() const { return data_; }
  size_t bytes() const { return bytes_; }

 private:
  uint8_t* data_ = nullptr;
  size_t bytes_ = 0, mapped_ = 0;
};

struct Program {
  std::vector<Op> ops;
  std::vector<size_t> buffer_floats;  // size of each arena buffer
  std::vector<std::string> stage_names;
  Slot x;  // the step input x_t
  Slot action, mode_logits, waypoint, gmm_means, gmm_logits;
  const KernelTable* kernels = nullptr;  // the fast kernels' variants
  PackedWeights packed;
  // The blob tensors a step reads in place (lock_memory locks them with
  // `packed`); the others were packed and their pages given back.
  std::vector<const TensorView*> in_place;
  // A format 1/2 blob's weights turned canonical (kernels/packing), for
  // the reference kernels that read them in place.
  std::deque<std::vector<uint8_t>> legacy;
  size_t weight_bytes = 0;  // in place + packed
};

// Calls f(slot) for every slot an op touches (valid or not).
template <class F>
void ForEachSlot(const Op& op, F&& f) {
  std::visit(
      [&](const auto& p) {
        for (const Slot& s : p.Slots()) f(s);
      },
      op.params);
}

// Builds the program for `config`, taking weights from `blob`. Every tensor
// the config needs must be present with the exact shape and finite; weight
// matrices and conv weights may be f32, f16 or int8 (per-row scales),
// everything else f32. A tensor the config does not use is an error too
// (naming it). Weights are packed for `kernels` and the blob's pages of the
// packed ones given back. The program points into `blob` (weights read in
// place) and `config` (normalization maps): both must outlive it unchanged.
struct ProgramOptions {
  int workers = 1;                       // threads that run a step: per-worker scratch
  bool fast_kernels = true;              // false: the reference kernels (no Winograd)
  const KernelTable* kernels = nullptr;  // required
};
Status BuildProgram(const ModelConfig& config, const Blob& blob, const ProgramOptions& options,
                    Program* program);

}  // namespace hydra
