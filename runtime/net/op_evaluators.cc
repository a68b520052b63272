#include "net/op_evaluators.h"

#include <cmath>
#include <cstring>
#include <type_traits>

#include "kernels/conv2d.h"
#include "kernels/conv2d_bf16.h"
#include "kernels/conv2d_f16.h"
#include "kernels/conv2d_int16.h"
#include "kernels/conv2d_int8.h"
#include "kernels/elementwise.h"
#include "kernels/linear.h"
#include "kernels/maxpool2d.h"
#include "kernels/quantize.h"
#include "kernels/spatial_softmax.h"
#include "net/parallel_ops.h"
#include "preprocess/frame_preprocess.h"

namespace hydra {
namespace {

template <class P>
const P& Params(const Op& op) {
  return *std::get_if<P>(&op.params);
}

void Preprocess(const Op& op, const StepContext& ctx) {
  const PreprocessOp& p = Params<PreprocessOp>(op);
  PreprocessFrame(ctx.config->cameras[p.camera], ctx.config->image_scale, ctx.obs->images[p.camera],
                  ctx.Floats(p.scratch), ctx.Floats(p.out));
}

ConvEpilogue Epilogue(const ConvOp& p, const StepContext& ctx) {
  ConvEpilogue e;
  e.bias = p.bias;
  e.relu = p.relu;
  e.residual = p.residual.valid() ? ctx.Floats(p.residual) : nullptr;
  return e;
}

void ConvDirect(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  ParallelConv(ctx.pool, *ctx.kernels, p.shape, ctx.Floats(p.in), p.weight, Epilogue(p, ctx),
               ctx.Floats(p.out));
}

void ConvWinograd(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  ParallelConvWinograd(ctx.pool, *ctx.kernels, p.shape, ctx.Floats(p.in), p.weight,
                       Epilogue(p, ctx), ctx.Floats(p.scratch), ctx.Floats(p.out));
}

void ConvF32Reference(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  ref::Conv2d(p.shape, ctx.Floats(p.in), p.weight, Epilogue(p, ctx), ctx.Floats(p.out));
}

void ConvF16(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  ParallelConvF16(ctx.pool, *ctx.kernels, p.shape, ctx.Floats(p.in), p.hweight, Epilogue(p, ctx),
                  reinterpret_cast<uint16_t*>(ctx.Bytes(p.scratch)), ctx.Floats(p.out));
}

void ConvF16Reference(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  uint16_t* in_half = reinterpret_cast<uint16_t*>(ctx.Bytes(p.scratch));
  ref::RoundToHalf(static_cast<size_t>(p.shape.in_channels) * p.shape.in_pixels(), ctx.Floats(p.in),
                   in_half);
  ref::Conv2dF16(p.shape, in_half, p.hweight, Epilogue(p, ctx), ctx.Floats(p.out));
}

void ConvBf16(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  ParallelConvBf16(ctx.pool, *ctx.kernels, p.shape, ctx.Floats(p.in), p.bweight, Epilogue(p, ctx),
                   reinterpret_cast<uint16_t*>(ctx.Bytes(p.scratch)), ctx.Floats(p.out));
}

void ConvBf16Reference(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  uint16_t* in_bf16 = reinterpret_cast<uint16_t*>(ctx.Bytes(p.scratch));
  ref::RoundToBf16(static_cast<size_t>(p.shape.in_channels) * p.shape.in_pixels(), ctx.Floats(p.in),
                   in_bf16);
  ref::Conv2dBf16(p.shape, in_bf16, p.bweight, Epilogue(p, ctx), ctx.Floats(p.out),
                  ctx.kernels->bf16_dot);
}

void ConvInt8(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  ParallelConvInt8(ctx.pool, *ctx.kernels, p.shape, ctx.Floats(p.in), p.qweight, p.scale,
                   Epilogue(p, ctx), ctx.Bytes(p.scratch), ctx.Floats(p.out));
}

// The direct int8 conv of the table member `kConv` (conv_int8_direct, or
// conv_int8_direct7 for 7-bit weights).
template <ConvInt8RangeFn KernelTable::*kConv>
void ConvInt8Direct(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  ParallelConvInt8Direct(ctx.pool, *ctx.kernels, ctx.kernels->*kConv, p.shape, ctx.Floats(p.in),
                         p.qweight, p.scale, Epilogue(p, ctx), ctx.Bytes(p.scratch),
                         ctx.Floats(p.out));
}

void ConvInt8Reference(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  ref::Conv2dInt8(p.shape, ctx.Floats(p.in), p.qweight, p.scale, Epilogue(p, ctx),
                  ctx.Floats(p.out));
}

void ConvInt16(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  ParallelConvInt16(ctx.pool, *ctx.kernels, p.shape, ctx.Floats(p.in), p.i16weight, p.scale,
                    p.pixel_scale, Epilogue(p, ctx),
                    reinterpret_cast<int16_t*>(ctx.Bytes(p.scratch)), ctx.Floats(p.out));
}

void ConvInt16Reference(const Op& op, const StepContext& ctx) {
  const ConvOp& p = Params<ConvOp>(op);
  int16_t* in_q = reinterpret_cast<int16_t*>(ctx.Bytes(p.scratch));
  QuantizeU8(static_cast<size_t>(p.shape.in_channels) * p.shape.in_pixels(), ctx.Floats(p.in),
             p.pixel_scale, in_q);
  ref::Conv2dInt16(p.shape, in_q, p.i16weight, p.scale, p.pixel_scale, Epilogue(p, ctx),
                   ctx.Floats(p.out));
}

void MaxPool(const Op& op, const StepContext& ctx) {
  const MaxPoolOp& p = Params<MaxPoolOp>(op);
  ParallelMaxPool3x3s2(ctx.pool, *ctx.kernels, p.images, p.height, p.width, p.channels,
                       ctx.Floats(p.in), ctx.Floats(p.out));
}

void MaxPoolReference(const Op& op, const StepContext& ctx) {
  const MaxPoolOp& p = Params<MaxPoolOp>(op);
  ref::MaxPool2d(p.images, p.height, p.width, p.channels, 3, 2, 1, ctx.Floats(p.in),
                 ctx.Floats(p.out));
}

void SpatialSoftmax(const Op& op, const StepContext& ctx) {
  const SpatialSoftmaxOp& p = Params<SpatialSoftmaxOp>(op);
  fast::SpatialSoftmax(*ctx.kernels, p.channels, p.height, p.width, p.keypoints,
                       ctx.config->keypoint_temperature, ctx.Floats(p.in), p.weight, p.bias,
                       ctx.Floats(p.scratch), ctx.Floats(p.out));
}

void SpatialSoftmaxReference(const Op& op, const StepContext& ctx) {
  const SpatialSoftmaxOp& p = Params<SpatialSoftmaxOp>(op);
  ref::SpatialSoftmax(p.channels, p.height, p.width, p.keypoints, ctx.config->keypoint_temperature,
                      ctx.Floats(p.in), p.weight, p.bias, ctx.Floats(p.out));
}

void LowDim(const Op& op, const StepContext& ctx) {
  const LowDimOp& p = Params<LowDimOp>(op);
  const float* x = ctx.obs->low_dim[p.input];
  float* y = ctx.Floats(p.out);
  if (p.offset == nullptr) {
    std::memcpy(y, x, sizeof(float) * p.dim);
    return;
  }
  for (int i = 0; i < p.dim; ++i) y[i] = (x[i] - p.offset[i]) / p.scale[i];
}

// y = W x + b, one struct per weight precision and kernel family.
struct MatVecF32 {
  static void Run(const Matrix& m, const StepContext& ctx, const float* x, float* y) {
    ParallelLinear(ctx.pool, *ctx.kernels, m.rows, m.cols, m.f32, m.bias, x, y);
  }
};
struct MatVecF32Reference {
  static void Run(const Matrix& m, const StepContext&, const float* x, float* y) {
    ref::Linear(m.rows, m.cols, m.f32, m.bias, x, y);
  }
};
struct MatVecF16 {
  static void Run(const Matrix& m, const StepContext& ctx, const float* x, float* y) {
    ParallelLinearF16(ctx.pool, *ctx.kernels, m.rows, m.cols, m.f16, m.bias, x, y);
  }
};
struct MatVecF16Reference {
  static void Run(const Matrix& m, const StepContext&, const float* x, float* y) {
    ref::LinearF16(m.rows, m.cols, m.f16, m.bias, x, y);
  }
};
struct MatVecInt8 {
  static void Run(const Matrix& m, const StepContext& ctx, const float* x, float* y) {
    ParallelLinearInt8(ctx.pool, *ctx.kernels, m.rows, m.cols, m.i8, m.scale, m.row_sums, m.bias, x,
                       m.unsigned_input, ctx.Bytes(m.quant_scratch), y);
  }
};
struct MatVecInt8Reference {
  static void Run(const Matrix& m, const StepContext&, const float* x, float* y) {
    ref::LinearInt8(m.rows, m.cols, m.i8, m.scale, m.bias, x, m.unsigned_input, y);
  }
};

template <class MatVec>
void Lstm(const Op& op, const StepContext& ctx) {
  const LstmOp& p = Params<LstmOp>(op);
  const int in_dim = p.w.cols - p.hidden;
  float* xh = ctx.Floats(p.xh);
  float* gates = ctx.Floats(p.gates);
  float* h = ctx.Floats(p.h);
  float* c = ctx.c + static_cast<size_t>(p.layer) * p.hidden;
  std::memcpy(xh, ctx.Floats(p.in), sizeof(float) * in_dim);
  std::memcpy(xh + in_dim, h, sizeof(float) * p.hidden);
  MatVec::Run(p.w, ctx, xh, gates);
  ref::LstmCell(p.hidden, gates, h, c);
}

template <class MatVec>
void Linear(const Op& op, const StepContext& ctx) {
  const LinearOp& p = Params<LinearOp>(op);
  float* y = ctx.Floats(p.out);
  MatVec::Run(p.w, ctx, ctx.Floats(p.in), y);
  if (p.act == Activation::kRelu) ref::Relu(p.w.rows, y);
  if (p.act == Activation::kTanh) ref::Tanh(p.w.rows, y);
}

// Eval<MatVec> for the matrix's precision and the kernel family.
template <template <class> class Eval>
Evaluator ForMatrix(const Matrix& m, bool reference) {
  if (m.i8 != nullptr) return reference ? Eval<MatVecInt8Reference>::kFn : Eval<MatVecInt8>::kFn;
  if (m.f16 != nullptr) return reference ? Eval<MatVecF16Reference>::kFn : Eval<MatVecF16>::kFn;
  return reference ? Eval<MatVecF32Reference>::kFn : Eval<MatVecF32>::kFn;
}
template <class MatVec>
struct LstmEval {
  static constexpr Evaluator kFn = Lstm<MatVec>;
};
template <class MatVec>
struct LinearEval {
  static constexpr Evaluator kFn = Linear<MatVec>;
};

void GmmSelect(const Op& op, const StepContext& ctx) {
  const GmmSelectOp& p = Params<GmmSelectOp>(op);
  const float* logits = ctx.Floats(p.logits);
  int best = 0;
  for (int k = 1; k < p.modes; ++k)
    if (logits[k] > logits[best]) best = k;
  std::memcpy(ctx.Floats(p.out), ctx.Floats(p.means) + static_cast<size_t>(best) * p.action_dim,
              sizeof(float) * p.action_dim);
}

void Affine(const Op& op, const StepContext& ctx) {
  const AffineOp& p = Params<AffineOp>(op);
  const float* x = ctx.Floats(p.in);
  float* y = ctx.Floats(p.out);
  for (int r = 0; r < p.repeat; ++r, x += p.dim, y += p.dim)
    for (int i = 0; i < p.dim; ++i) y[i] = x[i] * p.scale[i] + p.offset[i];
}

void Waypoint(const Op& op, const StepContext& ctx) {
  const WaypointOp& p = Params<WaypointOp>(op);
  float* y = ctx.Floats(p.out);
  std::memcpy(y, ctx.Floats(p.in), sizeof(float) * p.dim);
  const float n = std::sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6]) + 1e-8f;
  for (int i = 3; i < 7; ++i) y[i] /= n;
}

Evaluator ForConv(ConvKernel kernel) {
  switch (kernel) {
    case ConvKernel::kReferenceF32:
      return ConvF32Reference;
    case ConvKernel::kDirectF32:
      return ConvDirect;
    case ConvKernel::kWinogradF32:
      return ConvWinograd;
    case ConvKernel::kReferenceF16:
      return ConvF16Reference;
    case ConvKernel::kFp16:
      return ConvF16;
    case ConvKernel::kReferenceInt8:
      return ConvInt8Reference;
    case ConvKernel::kGemmInt8:
      return ConvInt8;
    case ConvKernel::kDirectInt8:
      return ConvInt8Direct<&KernelTable::conv_int8_direct>;
    case ConvKernel::kDirectInt7:
      return ConvInt8Direct<&KernelTable::conv_int8_direct7>;
    case ConvKernel::kReferenceBf16:
      return ConvBf16Reference;
    case ConvKernel::kBf16:
      return ConvBf16;
    case ConvKernel::kReferenceInt16:
      return ConvInt16Reference;
    case ConvKernel::kInt16:
      return ConvInt16;
  }
  return ConvF32Reference;
}

// "f32 (avx512)": a matrix's precision and the variant of its fast GEMV.
std::string MatrixKernel(const Matrix& m, bool reference, const KernelTable& k) {
  const char* precision = m.i8 ? "int8" : m.f16 ? "f16" : "f32";
  const char* isa = reference ? "reference"
                    : m.i8    ? k.linear_int8_isa
                    : m.f16   ? k.linear_f16_isa
                              : k.linear_isa;
  return std::string(precision) + " (" + isa + ")";
}

}  // namespace

std::string KernelDescription(const Op& op, bool reference, const KernelTable& k) {
  return std::visit(
      [&](const auto& p) -> std::string {
        using P = std::decay_t<decltype(p)>;
        if constexpr (std::is_same_v<P, PreprocessOp>) return "preprocess (opencv)";
        if constexpr (std::is_same_v<P, ConvOp>) {
          const ConvKernel c = p.kernel;
          const char* isa = c == ConvKernel::kGemmInt8     ? k.gemm_u8s8_isa
                            : c == ConvKernel::kDirectInt8 ? k.conv_int8_direct_isa
                            : c == ConvKernel::kDirectInt7 ? k.conv_int8_direct7_isa
                            : c == ConvKernel::kFp16       ? k.conv_f16_isa
                            : c == ConvKernel::kBf16       ? k.conv_bf16_isa
                            : c == ConvKernel::kInt16      ? k.conv_int16_isa
                            : c == ConvKernel::kDirectF32 || c == ConvKernel::kWinogradF32
                                ? k.conv_isa
                                : "reference";
          return std::string(ConvKernelName(c)) + " (" + isa + ")";
        }
        if constexpr (std::is_same_v<P, MaxPoolOp>)
          return reference ? "maxpool (reference)"
                           : std::string("maxpool 3x3/2 (") + k.maxpool_isa + ")";
        if constexpr (std::is_same_v<P, SpatialSoftmaxOp>)
          return std::string("spatial softmax (") + (reference ? "reference" : k.linear_isa) + ")";
        if constexpr (std::is_same_v<P, LowDimOp>) return "low-dim copy";
        if constexpr (std::is_same_v<P, LstmOp>) return "lstm " + MatrixKernel(p.w, reference, k);
        if constexpr (std::is_same_v<P, LinearOp>)
          return "linear " + MatrixKernel(p.w, reference, k);
        if constexpr (std::is_same_v<P, GmmSelectOp>) return "gmm select";
        if constexpr (std::is_same_v<P, AffineOp>) return "affine map to robot units";
        if constexpr (std::is_same_v<P, WaypointOp>) return "waypoint quaternion normalize";
      },
      op.params);
}

Evaluator ChooseEvaluator(const Op& op, bool reference) {
  return std::visit(
      [&](const auto& p) -> Evaluator {
        using P = std::decay_t<decltype(p)>;
        if constexpr (std::is_same_v<P, PreprocessOp>) return Preprocess;
        if constexpr (std::is_same_v<P, ConvOp>) return ForConv(p.kernel);
        if constexpr (std::is_same_v<P, MaxPoolOp>) return reference ? MaxPoolReference : MaxPool;
        if constexpr (std::is_same_v<P, SpatialSoftmaxOp>)
          return reference ? SpatialSoftmaxReference : SpatialSoftmax;
        if constexpr (std::is_same_v<P, LowDimOp>) return LowDim;
        if constexpr (std::is_same_v<P, LstmOp>) return ForMatrix<LstmEval>(p.w, reference);
        if constexpr (std::is_same_v<P, LinearOp>) return ForMatrix<LinearEval>(p.w, reference);
        if constexpr (std::is_same_v<P, GmmSelectOp>) return GmmSelect;
        if constexpr (std::is_same_v<P, AffineOp>) return Affine;
        if constexpr (std::is_same_v<P, WaypointOp>) return Waypoint;
      },
      op.params);
}

}  // namespace hydra
