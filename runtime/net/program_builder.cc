#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <set>
#include <utility>

#include "blob/blob_format.h"
#include "hydra/policy.h"
#include "kernels/conv2d.h"
#include "kernels/conv2d_int16.h"
#include "kernels/conv2d_int8.h"
#include "kernels/packing/weight_packing.h"
#include "net/program.h"
#include "net/tensor_names.h"
#include "preprocess/frame_preprocess.h"
#include "util/status_macros.h"

namespace hydra {
namespace {

using namespace tensor_names;  // NOLINT: the generated name table

// A weight in its canonical layout: the blob's own bytes (format 3), or a
// format 1/2 blob's kernel layout turned canonical into Program::legacy.
struct Canonical {
  const TensorView* tensor = nullptr;
  const void* data = nullptr;
  bool copy = false;  // data is a legacy copy, already checked finite
  DType dtype() const { return tensor->dtype; }
  const float* scales() const { return tensor->scales; }
};

// One packed weight: its size, how to make it from canonical tensors (which
// are checked finite first, then their pages given back), and which op field
// points at it.
struct PackJob {
  size_t bytes = 0;
  std::vector<Canonical> sources;
  std::function<void(uint8_t*)> fill, bind;
};

class Builder {
 public:
  Builder(const ModelConfig& c, const Blob& blob, const ProgramOptions& o, Program* p)
      : config_(c),
        blob_(blob),
        options_(o),
        program_(p),
        legacy_(blob.version() <= blob::kLastKernelLayoutVersion) {}

  Status Build() {
    program_->kernels = options_.kernels;
    lstm_input_ = NewBuffer(config_.input_dim());
    program_->x = lstm_input_;
    HYDRA_RETURN_IF_ERROR(Encoders());
    HYDRA_RETURN_IF_ERROR(DenseNet());
    if (config_.has_sparse_head) HYDRA_RETURN_IF_ERROR(SparseNet());
    for (const auto& t : blob_.tensors())
      if (!used_.count(t.name))
        return Status(StatusCode::kInvalidArgument,
                      "tensor '" + t.name + "' is in the blob but not used by its config");
    return Pack();
  }

 private:
  // Lays the jobs out in one aligned buffer, checks and packs each, points
  // its op at it and gives back the blob pages it was packed from.
  Status Pack() {
    constexpr size_t kAlign = 64;
    std::vector<size_t> offsets;
    size_t total = 0;
    for (const PackJob& job : packs_) {
      offsets.push_back(total);
      total += (job.bytes + kAlign - 1) / kAlign * kAlign;
    }
    program_->packed = PackedWeights(total);
    uint8_t* data = program_->packed.data();
    if (total > 0 && data == nullptr)
      return Status(StatusCode::kIoError,
                    "cannot map " + std::to_string(total) + " bytes for the packed weights");
    for (size_t i = 0; i < packs_.size(); ++i) {
      for (const Canonical& c : packs_[i].sources) HYDRA_RETURN_IF_ERROR(CheckData(c));
      packs_[i].fill(data + offsets[i]);
      packs_[i].bind(data + offsets[i]);
      for (const Canonical& c : packs_[i].sources)
        if (!c.copy) blob_.ReleasePages(*c.tensor);
    }
    program_->weight_bytes += total;
    return Status::Ok();
  }

  template <class P>
  P& OpAt(size_t index) {
    return *std::get_if<P>(&program_->ops[index].params);
  }
  size_t LastOp() const { return program_->ops.size() - 1; }

  void AddPack(size_t bytes, std::vector<Canonical> sources, std::function<void(uint8_t*)> fill,
               std::function<void(uint8_t*)> bind) {
    packs_.push_back(PackJob{bytes, std::move(sources), std::move(fill), std::move(bind)});
  }

  Slot NewBuffer(size_t floats) {
    program_->buffer_floats.push_back(floats);
    return Slot{static_cast<int>(program_->buffer_floats.size()) - 1, 0};
  }
  int Stage(const std::string& name) {
    for (size_t i = 0; i < program_->stage_names.size(); ++i)
      if (program_->stage_names[i] == name) return static_cast<int>(i);
    program_->stage_names.push_back(name);
    return static_cast<int>(program_->stage_names.size()) - 1;
  }
  template <class P>
  void Emit(const P& params) {
    program_->ops.push_back(Op{stage_, params});
  }

  // The tensor `name` with exactly `dims`; marks it used.
  Status Lookup(const std::string& name, const std::vector<int64_t>& dims, const TensorView** out) {
    const TensorView* t = blob_.Find(name);
    std::string want = "[";
    for (size_t i = 0; i < dims.size(); ++i) want += (i ? ", " : "") + std::to_string(dims[i]);
    want += "]";
    if (t == nullptr)
      return Status(StatusCode::kNotFound,
                    "tensor '" + name + "' " + want + " is missing from the blob");
    bool same = t->rank == static_cast<int>(dims.size());
    for (int i = 0; same && i < t->rank; ++i) same = t->dims[i] == dims[i];
    if (!same)
      return Status(
          StatusCode::kInvalidArgument,
          "tensor '" + name + "' has shape " + t->ShapeString() + ", the config needs " + want);
    used_.insert(name);
    *out = t;
    return Status::Ok();
  }

  // The step reads `t` from the mapping: checked finite, counted, locked by
  // lock_memory.
  Status InPlace(const TensorView* t) {
    HYDRA_RETURN_IF_ERROR(CheckData(Canonical{t, t->data}));
    program_->in_place.push_back(t);
    program_->weight_bytes += t->bytes + sizeof(float) * t->scale_count;
    return Status::Ok();
  }

  // f32 and f16 data is finite; int8 scales were checked at lookup.
  static Status CheckData(const Canonical& c) {
    if (c.copy) return Status::Ok();
    const TensorView& t = *c.tensor;
    if (t.dtype == DType::kF32) return CheckFinite(t.name, t.f32(), t.numel());
    if (t.dtype == DType::kF16)
      return CheckFinite16(t.name, static_cast<const uint16_t*>(t.data), t.numel(), 0x7C00);
    if (t.dtype == DType::kBf16)
      return CheckFinite16(t.name, static_cast<const uint16_t*>(t.data), t.numel(), 0x7F80);
    return Status::Ok();
  }

  // Scans branch-free (an exponent of all ones is Inf or NaN), then names the
  // first bad element.
  static Status CheckFinite(const std::string& name, const float* v, int64_t n) {
    uint32_t all_ones = 0;
    for (int64_t i = 0; i < n; ++i) {
      uint32_t bits;
      std::memcpy(&bits, v + i, sizeof bits);
      all_ones |= static_cast<uint32_t>((bits & 0x7F800000u) == 0x7F800000u);
    }
    if (all_ones == 0) return Status::Ok();
    for (int64_t i = 0; i < n; ++i)
      if (!std::isfinite(v[i]))
        return Status(StatusCode::kInvalidArgument, "tensor '" + name + "' holds " +
                                                        (std::isnan(v[i]) ? "NaN" : "Inf") +
                                                        " at element " + std::to_string(i));
    return Status::Ok();
  }

  // 16-bit floats (IEEE half: exponent 0x7C00; bf16: 0x7F80): an exponent of
  // all ones is Inf (zero mantissa) or NaN.
  static Status CheckFinite16(const std::string& name, const uint16_t* v, int64_t n,
                              uint16_t exponent) {
    const uint16_t mantissa = static_cast<uint16_t>((exponent & -exponent) - 1);
    for (int64_t i = 0; i < n; ++i)
      if ((v[i] & exponent) == exponent)
        return Status(StatusCode::kInvalidArgument, "tensor '" + name + "' holds " +
                                                        ((v[i] & mantissa) ? "NaN" : "Inf") +
                                                        " at element " + std::to_string(i));
    return Status::Ok();
  }

  // An int8 row scale must be finite, > 0 and small enough that the row's
  // largest int32 accumulation (127 * 255 per column of the GEMV's row) times
  // it stays a finite float: then an input with |x| <= 255 cannot overflow
  // the output.
  // The same for int16 with 32767 for 127.
  static Status CheckScales(const std::string& name, const TensorView& t, int64_t cols) {
    const bool i16 = t.dtype == DType::kI16;
    const double bound =
        std::numeric_limits<float>::max() / ((i16 ? kInt16Max : 127.0) * 255.0 * cols);
    for (size_t i = 0; i < t.scale_count; ++i)
      if (!(t.scales[i] > 0.f) || !(t.scales[i] <= bound)) {
        char text[160];
        std::snprintf(text, sizeof text,
                      "has scale %g at row %zu; %s scales must be in (0, %.3g] (FLT_MAX / "
                      "(%d * 255 * %lld columns))",
                      t.scales[i], i, i16 ? "int16" : "int8", bound, i16 ? kInt16Max : 127,
                      static_cast<long long>(cols));
        return Status(StatusCode::kInvalidArgument, "tensor '" + name + "' " + text);
      }
    return Status::Ok();
  }

  // A float32 tensor with exactly `dims`, all finite.
  Status Weight(const std::string& name, std::vector<int64_t> dims, const float** out) {
    const TensorView* t = nullptr;
    HYDRA_RETURN_IF_ERROR(Lookup(name, dims, &t));
    if (t->dtype != DType::kF32)
      return Status(StatusCode::kUnsupported,
                    "tensor '" + name + "' is " + DTypeName(t->dtype) + "; it must be f32");
    HYDRA_RETURN_IF_ERROR(InPlace(t));
    *out = t->f32();
    return Status::Ok();
  }

  // A weight matrix (2-d) or conv weight (4-d) of exactly `dims`: f32, f16
  // or int8 with one bounded positive scale per row. Its data is checked
  // where it is used (InPlace, or packing).
  // `gemv_columns`: the row length the kernel multiplies (an LSTM half's
  // joined row); 0: the tensor's own.
  // `conv`: bf16 and int16 per row are accepted too (a format 3 conv weight).
  Status WeightTensor(const std::string& name, std::vector<int64_t> dims, const TensorView** out,
                      int64_t gemv_columns = 0, bool conv = false) {
    const TensorView* t = nullptr;
    HYDRA_RETURN_IF_ERROR(Lookup(name, dims, &t));
    const bool i16 = conv && t->dtype == DType::kI16;
    if ((t->dtype == DType::kI8 || i16) && t->quant_axis == 0) {
      HYDRA_RETURN_IF_ERROR(
          CheckScales(name, *t, gemv_columns ? gemv_columns : t->numel() / t->dims[0]));
    } else if (t->dtype != DType::kF32 && t->dtype != DType::kF16 &&
               !(conv && t->dtype == DType::kBf16)) {
      return Status(StatusCode::kUnsupported,
                    "tensor '" + name + "' is " + DTypeName(t->dtype) +
                        "; weight matrices must be f32, f16 or int8 per row (conv weights also "
                        "bf16 or int16 per row)");
    }
    *out = t;
    return Status::Ok();
  }

  // Points `m` at weights of `dtype` (and int8 scales).
  static void SetWeights(DType dtype, const void* data, const float* scales, Matrix* m) {
    m->f32 = dtype == DType::kF32 ? static_cast<const float*>(data) : nullptr;
    m->f16 = dtype == DType::kF16 ? static_cast<const uint16_t*>(data) : nullptr;
    m->i8 = dtype == DType::kI8 ? static_cast<const int8_t*>(data) : nullptr;
    m->scale = dtype == DType::kI8 ? scales : nullptr;
  }

  // A weight matrix read in place.
  Status Weights(const std::string& name, std::vector<int64_t> dims, Matrix* m) {
    const TensorView* t = nullptr;
    HYDRA_RETURN_IF_ERROR(WeightTensor(name, dims, &t));
    HYDRA_RETURN_IF_ERROR(InPlace(t));
    SetWeights(t->dtype, t->data, t->scales, m);
    return Status::Ok();
  }

  // A rows x cols linear map `name` (.weight, .bias); int8 gets its row sums
  // and a scratch for the quantized input.
  Status LinearWeights(const std::string& name, int rows, int cols, bool relu_input, Matrix* m) {
    m->rows = rows;
    m->cols = cols;
    m->unsigned_input = relu_input;
    HYDRA_RETURN_IF_ERROR(Weights(name + kWeightSuffix, {rows, cols}, m));
    HYDRA_RETURN_IF_ERROR(Weight(name + kBiasSuffix, {rows}, &m->bias));
    if (m->i8) m->quant_scratch = NewBuffer(FloatsFor(cols));
    return Status::Ok();
  }

  // The row sums of the last op's int8 matrix (the unsigned-activation trick
  // of the int8 GEMV); `matrix` finds it in the op. Packed after the matrix
  // itself, when it is packed too (an LSTM's).
  void PackRowSums(Matrix* (*matrix)(Op&)) {
    const size_t at = LastOp();
    AddPack(
        sizeof(int32_t) * matrix(program_->ops[at])->rows, {},
        [=](uint8_t* d) {
          const Matrix& m = *matrix(program_->ops[at]);
          Int8RowSums(m.rows, m.cols, m.i8, Sums(d));
        },
        [=](uint8_t* d) { matrix(program_->ops[at])->row_sums = Sums(d); });
  }
  static int32_t* Sums(uint8_t* d) { return reinterpret_cast<int32_t*>(d); }

  static size_t FloatsFor(size_t bytes) { return (bytes + 3) / 4; }

  // The conv weight `name` in canonical OIHW: the blob's (format 3) or its
  // old kernel layout turned canonical (format 1/2: f32 / f16 blocked
  // [Cout / 16, k, k, Cin * 16], int8 [Cout, k, k, Cin4]).
  Status ConvWeights(const std::string& name, const ConvShape& s, Canonical* w) {
    if (!legacy_) {
      HYDRA_RETURN_IF_ERROR(WeightTensor(name, {s.out_channels, s.in_channels, s.kernel, s.kernel},
                                         &w->tensor, 0, true));
      w->data = w->tensor->data;
      return Status::Ok();
    }
    const TensorView* t = blob_.Find(name);
    const bool int8 = t != nullptr && t->dtype == DType::kI8;
    HYDRA_RETURN_IF_ERROR(WeightTensor(
        name,
        int8 ? std::vector<int64_t>{s.out_channels, s.kernel, s.kernel, s.int8_channels()}
             : std::vector<int64_t>{s.out_channels / kConvBlock, s.kernel, s.kernel,
                                    s.in_channels * kConvBlock},
        &t));
    HYDRA_RETURN_IF_ERROR(CheckData(Canonical{t, t->data}));
    std::vector<uint8_t>& copy =
        program_->legacy.emplace_back(DTypeSize(t->dtype) * s.out_channels * s.patch());
    if (t->dtype == DType::kF32)
      UnpackConvBlocked(s, t->f32(), reinterpret_cast<float*>(copy.data()));
    else if (t->dtype == DType::kF16)
      UnpackConvBlocked(s, static_cast<const uint16_t*>(t->data),
                        reinterpret_cast<uint16_t*>(copy.data()));
    else
      UnpackConvInt8(s, static_cast<const int8_t*>(t->data),
                     reinterpret_cast<int8_t*>(copy.data()));
    blob_.ReleasePages(*t);
    *w = Canonical{t, copy.data(), true};
    return Status::Ok();
  }

  // Every weight of the int8 conv `w` within the 7-bit option's +-kInt7Max.
  static bool SevenBit(const ConvShape& s, const Canonical& w) {
    const int8_t* q = static_cast<const int8_t*>(w.data);
    const size_t n = static_cast<size_t>(s.out_channels) * s.patch();
    return std::all_of(q, q + n,
                       [](int8_t v) { return v >= -fast::kInt7Max && v <= fast::kInt7Max; });
  }

  // The kernel for a conv with weights `w`.
  ConvKernel ChooseConvKernel(const Canonical& w, const ConvShape& s) const {
    const bool fast = options_.fast_kernels;
    const DType dtype = w.dtype();
    if (dtype == DType::kI8) {
      if (!fast) return ConvKernel::kReferenceInt8;
      const bool direct_shape = s.out_channels % kConvBlock == 0 &&
                                s.kernel * s.int8_channels() <= fast::kDirectConvMaxRow;
      if (direct_shape && options_.kernels->conv_int8_direct) return ConvKernel::kDirectInt8;
      if (direct_shape && options_.kernels->conv_int8_direct7 && SevenBit(s, w))
        return ConvKernel::kDirectInt7;
      return ConvKernel::kGemmInt8;
    }
    if (dtype == DType::kF16)
      return fast && options_.kernels->conv_f16 ? ConvKernel::kFp16 : ConvKernel::kReferenceF16;
    if (dtype == DType::kBf16)
      return fast && options_.kernels->conv_bf16 ? ConvKernel::kBf16 : ConvKernel::kReferenceBf16;
    if (dtype == DType::kI16)
      return fast && options_.kernels->conv_int16 ? ConvKernel::kInt16
                                                  : ConvKernel::kReferenceInt16;
    if (!fast) return ConvKernel::kReferenceF32;
    return fast::WinogradSuits(s) ? ConvKernel::kWinogradF32 : ConvKernel::kDirectF32;
  }

  // Packs `w` for the emitted conv's kernel, or reads it in place (the
  // reference kernels), and points the op at it.
  Status BindConvWeights(const ConvShape& s, ConvKernel kernel, const Canonical& w) {
    const size_t at = LastOp();
    auto set = [this, at](const void* d) {
      ConvOp& op = OpAt<ConvOp>(at);
      if (op.weight) op.weight = static_cast<const float*>(d);
      if (op.hweight) op.hweight = static_cast<const uint16_t*>(d);
      if (op.bweight) op.bweight = static_cast<const uint16_t*>(d);
      if (op.qweight) op.qweight = static_cast<const int8_t*>(d);
      if (op.i16weight) op.i16weight = static_cast<const int16_t*>(d);
    };
    const void* src = w.data;
    const size_t values = static_cast<size_t>(s.out_channels) * s.patch();
    switch (kernel) {
      case ConvKernel::kReferenceF32:
      case ConvKernel::kReferenceF16:
      case ConvKernel::kReferenceInt8:
      case ConvKernel::kReferenceBf16:
      case ConvKernel::kReferenceInt16:
        if (w.copy)
          program_->weight_bytes += DTypeSize(w.dtype()) * values;
        else
          HYDRA_RETURN_IF_ERROR(InPlace(w.tensor));
        set(src);
        return Status::Ok();
      case ConvKernel::kDirectF32:
        AddPack(
            sizeof(float) * values, {w},
            [=](uint8_t* d) {
              PackConvBlocked(s, static_cast<const float*>(src), reinterpret_cast<float*>(d));
            },
            set);
        return Status::Ok();
      case ConvKernel::kWinogradF32:
        AddPack(
            sizeof(float) * fast::WinogradWeightFloats(s), {w},
            [=](uint8_t* d) {
              fast::WinogradWeights(s, static_cast<const float*>(src), reinterpret_cast<float*>(d));
            },
            set);
        return Status::Ok();
      case ConvKernel::kFp16:
        AddPack(
            sizeof(uint16_t) * values, {w},
            [=](uint8_t* d) {
              PackConvBlocked(s, static_cast<const uint16_t*>(src), reinterpret_cast<uint16_t*>(d));
            },
            set);
        return Status::Ok();
      case ConvKernel::kBf16:
      case ConvKernel::kInt16: {
        const bool quads =
            kernel == ConvKernel::kBf16 && options_.kernels->bf16_layout == Bf16Layout::kRowQuads;
        AddPack(
            sizeof(uint16_t) * (quads ? PackedConvRowQuadValues(s) : PackedConvRowPairValues(s)),
            {w},
            [=](uint8_t* d) {
              (quads ? PackConvRowQuads : PackConvRowPairs)(s, static_cast<const uint16_t*>(src),
                                                            reinterpret_cast<uint16_t*>(d));
            },
            set);
        return Status::Ok();
      }
      case ConvKernel::kDirectInt8:
        if (options_.kernels->int8_direct_layout == Int8DirectLayout::kOctets) {
          AddPack(
              PackedConvInt8OctetBytes(s), {w},
              [=](uint8_t* d) {
                PackConvInt8Octets(s, static_cast<const int8_t*>(src),
                                   reinterpret_cast<int8_t*>(d));
              },
              set);
          return Status::Ok();
        }
        [[fallthrough]];
      case ConvKernel::kDirectInt7:
        AddPack(
            PackedConvInt8Bytes(s), {w},
            [=](uint8_t* d) {
              PackConvInt8Quads(s, static_cast<const int8_t*>(src), reinterpret_cast<int8_t*>(d));
            },
            set);
        return Status::Ok();
      case ConvKernel::kGemmInt8:
        AddPack(
            PackedConvInt8Bytes(s), {w},
            [=](uint8_t* d) {
              PackConvInt8(s, static_cast<const int8_t*>(src), reinterpret_cast<int8_t*>(d));
            },
            set);
        return Status::Ok();
    }
    return Status::Ok();
  }

  // `pixel_scale`: the input is a camera's exact pixels times it (the stem of
  // cameras without a resize), which int16 weights need; 0 where it is not.
  Status Conv(const std::string& name, ConvShape s, Slot in, Slot residual, bool relu, Slot* out,
              float pixel_scale = 0.f) {
    Canonical w;
    HYDRA_RETURN_IF_ERROR(ConvWeights(name + kWeightSuffix, s, &w));
    if (w.dtype() == DType::kI16) {
      if (pixel_scale <= 0.f)
        return Status(StatusCode::kUnsupported,
                      "conv '" + name +
                          "' has int16 weights, which need a camera's exact pixels as the input: "
                          "only the stem of cameras without a resize takes them");
    }
    if (w.dtype() != DType::kI8 &&
        (s.out_channels % kConvBlock != 0 || s.kernel * s.in_channels > fast::kDirectConvMaxRow))
      return Status(StatusCode::kUnsupported,
                    "conv '" + name + "': " + std::to_string(s.in_channels) + " -> " +
                        std::to_string(s.out_channels) + " channels, kernel " +
                        std::to_string(s.kernel) +
                        "; f32, f16 and bf16 convs need Cout a multiple of 16 and kernel * Cin <= "
                        "1536");
    ConvOp op;
    op.shape = s;
    op.kernel = ChooseConvKernel(w, s);
    // Non-null marks the precision until the packed weights are bound.
    op.weight = w.dtype() == DType::kF32 ? static_cast<const float*>(w.data) : nullptr;
    op.hweight = w.dtype() == DType::kF16 ? static_cast<const uint16_t*>(w.data) : nullptr;
    op.bweight = w.dtype() == DType::kBf16 ? static_cast<const uint16_t*>(w.data) : nullptr;
    op.qweight = w.dtype() == DType::kI8 ? static_cast<const int8_t*>(w.data) : nullptr;
    op.i16weight = w.dtype() == DType::kI16 ? static_cast<const int16_t*>(w.data) : nullptr;
    const bool scaled = w.dtype() == DType::kI8 || w.dtype() == DType::kI16;
    op.scale = scaled ? w.scales() : nullptr;
    op.pixel_scale = w.dtype() == DType::kI16 ? pixel_scale : 0.f;
    HYDRA_RETURN_IF_ERROR(Weight(name + kBiasSuffix, {s.out_channels}, &op.bias));
    *out = NewBuffer(static_cast<size_t>(s.out_channels) * s.out_columns());
    op.relu = relu;
    op.in = in;
    op.residual = residual;
    op.out = *out;
    if (op.kernel == ConvKernel::kGemmInt8)
      op.scratch = NewBuffer(FloatsFor(fast::ConvInt8ScratchBytes(s)));
    if (op.kernel == ConvKernel::kDirectInt8 || op.kernel == ConvKernel::kDirectInt7)
      op.scratch = NewBuffer(FloatsFor(static_cast<size_t>(s.int8_channels()) * s.in_pixels()));
    if (op.hweight || op.bweight)
      op.scratch = NewBuffer(FloatsFor(sizeof(uint16_t) * s.in_channels * s.in_pixels()));
    if (op.i16weight)
      op.scratch = NewBuffer(
          FloatsFor(sizeof(int16_t) * (s.in_channels * s.in_pixels() + kInt16InputSlack)));
    if (op.kernel == ConvKernel::kWinogradF32)
      op.scratch = NewBuffer(fast::WinogradScratchFloats(s) * options_.workers);
    Emit(op);
    return BindConvWeights(s, op.kernel, w);
  }

  // A batch of feature maps, NHWC.
  struct FeatureMap {
    Slot slot;
    int channels = 0, height = 0, width = 0;
  };

  // ResNet-18 trunk `trunk` run once over `cams` (a batch: the cameras of a
  // shared trunk), then SpatialSoftmax [+ Linear + ReLU] per camera into x_t
  // at x_offset[camera].
  Status EncoderPass(int trunk, const std::vector<int>& cams, const std::vector<int>& x_offset) {
    const int nb = static_cast<int>(cams.size());
    std::string names;
    const Slot image = PreprocessBatch(cams, &names);
    stage_ = Stage("encoder:" + names);
    FeatureMap map;
    HYDRA_RETURN_IF_ERROR(Stem(trunk, cams, image, &map));
    HYDRA_RETURN_IF_ERROR(ResidualStages(trunk, nb, &map));
    return Keypoints(trunk, cams, x_offset, map);
  }

  // Each camera's preprocess op (a stage of its own) into one NHWC batch;
  // *names joins the cameras' names with '+'.
  Slot PreprocessBatch(const std::vector<int>& cams, std::string* names) {
    const int nb = static_cast<int>(cams.size());
    const CameraConfig& c0 = config_.cameras[cams[0]];
    const size_t plane = size_t{1} * c0.crop_height * c0.crop_width;
    const Slot image = NewBuffer(3 * nb * plane);  // NHWC, like every feature map
    for (int b = 0; b < nb; ++b) {
      const CameraConfig& cc = config_.cameras[cams[b]];
      *names += (b ? "+" : "") + cc.name;
      stage_ = Stage("preprocess:" + cc.name);
      PreprocessOp op;
      op.camera = cams[b];
      op.out = Slot{image.buffer, static_cast<int>(b * 3 * plane)};
      op.scratch = NewBuffer(PreprocessScratchFloats(cc));
      Emit(op);
    }
    return image;
  }

  // The stem over the crops of cameras `cams` (one size): 7x7/2 conv + ReLU,
  // then 3x3/2 max pooling.
  Status Stem(int trunk, const std::vector<int>& cams, Slot image, FeatureMap* out) {
    const int nb = static_cast<int>(cams.size());
    const CameraConfig& c0 = config_.cameras[cams[0]];
    Slot cur;
    constexpr int kColours = 3, kKernel = 7;
    static_assert(kColours * kKernel * kKernel <= kInt16MaxDepth, "int16 stem sums fit int32");
    const ConvShape s = ConvShape{}
                            .InChannels(kColours)
                            .InSize(c0.crop_height, c0.crop_width)
                            .OutChannels(64)
                            .Kernel(kKernel)
                            .Stride(2)
                            .Pad(3)
                            .Batch(nb);
    // Without a resize the crops are whole pixels times image_scale.
    bool pixels = true;
    for (int c : cams) pixels = pixels && config_.cameras[c].resize_height == 0;
    HYDRA_RETURN_IF_ERROR(Conv(TensorName(kStem, {{"trunk", trunk}}), s, image, Slot{}, true, &cur,
                               pixels ? config_.image_scale : 0.f));
    const int h = s.out_height(), w = s.out_width();
    const int ph = (h + 2 - 3) / 2 + 1, pw = (w + 2 - 3) / 2 + 1;
    const Slot pooled = NewBuffer(size_t{64} * nb * ph * pw);
    MaxPoolOp op;
    op.in = cur;
    op.out = pooled;
    op.images = nb;
    op.channels = 64;
    op.height = h;
    op.width = w;
    Emit(op);
    *out = FeatureMap{pooled, 64, ph, pw};
    return Status::Ok();
  }

  // Layers 1-4 of two basic blocks each (a downsampling shortcut where the
  // stride or width changes), over *map in place.
  Status ResidualStages(int trunk, int nb, FeatureMap* map) {
    Slot cur = map->slot;
    int ch = map->channels, h = map->height, w = map->width;
    for (int layer = 1; layer <= 4; ++layer) {
      const int out_ch = 64 << (layer - 1);
      for (int block = 0; block < 2; ++block) {
        auto conv_name = [&](std::string_view conv) {
          return TensorName(kBlockConv,
                            {{"trunk", trunk}, {"stage", layer}, {"block", block}, {"conv", conv}});
        };
        const int stride = (layer > 1 && block == 0) ? 2 : 1;
        Slot shortcut = cur;
        const ConvShape in_shape = ConvShape{}.InChannels(ch).InSize(h, w).Batch(nb);
        const ConvShape s1 = in_shape.OutChannels(out_ch).Kernel(3).Stride(stride).Pad(1);
        if (stride != 1 || ch != out_ch) {
          const ConvShape sd = in_shape.OutChannels(out_ch).Kernel(1).Stride(stride).Pad(0);
          HYDRA_RETURN_IF_ERROR(Conv(conv_name("downsample"), sd, cur, Slot{}, false, &shortcut));
        }
        Slot mid, out;
        HYDRA_RETURN_IF_ERROR(Conv(conv_name("conv1"), s1, cur, Slot{}, true, &mid));
        const ConvShape s2 = ConvShape{}
                                 .InChannels(out_ch)
                                 .InSize(s1.out_height(), s1.out_width())
                                 .OutChannels(out_ch)
                                 .Kernel(3)
                                 .Pad(1)
                                 .Batch(nb);
        HYDRA_RETURN_IF_ERROR(Conv(conv_name("conv2"), s2, mid, shortcut, true, &out));
        cur = out;
        ch = out_ch;
        h = s2.out_height();
        w = s2.out_width();
      }
    }
    *map = FeatureMap{cur, ch, h, w};
    return Status::Ok();
  }

  // SpatialSoftmax [+ Linear + ReLU] over each camera's 512-channel map into
  // x_t at x_offset[camera].
  Status Keypoints(int trunk, const std::vector<int>& cams, const std::vector<int>& x_offset,
                   const FeatureMap& map) {
    const int k = config_.num_keypoints, h = map.height, w = map.width;
    const float *kw = nullptr, *kb = nullptr;
    const std::string keypoints = TensorName(kKeypoints, {{"trunk", trunk}});
    HYDRA_RETURN_IF_ERROR(Weight(keypoints + kWeightSuffix, {k, 512}, &kw));
    HYDRA_RETURN_IF_ERROR(Weight(keypoints + kBiasSuffix, {k}, &kb));
    const bool feature = config_.keypoint_feature_dim > 0;
    for (size_t b = 0; b < cams.size(); ++b) {
      const Slot x_slot{lstm_input_.buffer, x_offset[cams[b]]};
      const Slot kp = feature ? NewBuffer(2 * k) : x_slot;
      SpatialSoftmaxOp op;
      op.weight = kw;
      op.bias = kb;
      op.in = Slot{map.slot.buffer, static_cast<int>(b) * h * w * 512};
      op.out = kp;
      op.channels = 512;
      op.height = h;
      op.width = w;
      op.keypoints = k;
      op.scratch = NewBuffer(static_cast<size_t>(k) * h * w);
      Emit(op);
      if (feature)
        HYDRA_RETURN_IF_ERROR(Linear(TensorName(kFeature, {{"trunk", trunk}}),
                                     config_.keypoint_feature_dim, 2 * k, kp, x_slot,
                                     Activation::kRelu));
    }
    return Status::Ok();
  }

  // `relu_input`: the input is a ReLU output (int8 quantizes it as uint8).
  Status Linear(const std::string& name, int rows, int cols, Slot in, Slot out, Activation act,
                bool relu_input = false) {
    LinearOp op;
    HYDRA_RETURN_IF_ERROR(LinearWeights(name, rows, cols, relu_input, &op.w));
    op.in = in;
    op.out = out;
    op.act = act;
    Emit(op);
    if (op.w.i8) PackRowSums([](Op& o) { return &std::get_if<LinearOp>(&o.params)->w; });
    return Status::Ok();
  }

  // Linear layers with ReLU between them; the last layer gets `last_act`.
  // `head`'s MLP ({head}.{index} in the name table).
  Status Mlp(std::string_view head, int in_dim, const std::vector<int>& hidden, int out_dim,
             Slot in, Slot out, Activation last_act) {
    int d = in_dim;
    Slot cur = in;
    const int n = static_cast<int>(hidden.size());
    for (int j = 0; j < n; ++j) {
      const Slot next = NewBuffer(hidden[j]);
      HYDRA_RETURN_IF_ERROR(Linear(TensorName(kMlp, {{"head", head}, {"index", j}}), hidden[j], d,
                                   cur, next, Activation::kRelu, j > 0));
      cur = next;
      d = hidden[j];
    }
    return Linear(TensorName(kMlp, {{"head", head}, {"index", n}}), out_dim, d, cur, out, last_act,
                  n > 0);
  }

  Status Encoders() {
    // x_t offsets in feature_order
    std::vector<int> cam_offset(config_.cameras.size()), low_offset(config_.low_dim.size());
    int offset = 0;
    for (const std::string& name : config_.feature_order) {
      for (size_t i = 0; i < config_.cameras.size(); ++i)
        if (config_.cameras[i].name == name) {
          cam_offset[i] = offset;
          offset += config_.camera_feature_dim();
        }
      for (size_t i = 0; i < config_.low_dim.size(); ++i)
        if (config_.low_dim[i].name == name) {
          low_offset[i] = offset;
          offset += config_.low_dim[i].dim;
        }
    }
    if (config_.shared_trunk && !config_.cameras.empty()) {
      std::vector<int> all(config_.cameras.size());
      for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
      HYDRA_RETURN_IF_ERROR(EncoderPass(0, all, cam_offset));
    } else {
      for (size_t i = 0; i < config_.cameras.size(); ++i)
        HYDRA_RETURN_IF_ERROR(EncoderPass(static_cast<int>(i), {static_cast<int>(i)}, cam_offset));
    }
    for (size_t i = 0; i < config_.low_dim.size(); ++i) {
      stage_ = Stage("preprocess:low_dim");
      LowDimOp op;
      op.input = static_cast<int>(i);
      op.out = Slot{lstm_input_.buffer, low_offset[i]};
      op.dim = config_.low_dim[i].dim;
      const AffineMap& m = config_.low_dim[i].normalization;
      if (!m.empty()) {
        op.offset = m.offset.data();
        op.scale = m.scale.data();
      }
      Emit(op);
    }
    return Status::Ok();
  }

  Status DenseNet() {
    stage_ = Stage("lstm");
    const int hdim = config_.lstm_hidden;
    for (int l = 0; l < config_.lstm_layers; ++l) {
      const int in_dim = l == 0 ? config_.input_dim() : hdim;
      const std::string p = TensorName(kLstm, {{"layer", l}});
      LstmOp op;
      op.layer = l;
      op.hidden = hdim;
      op.in = l == 0 ? lstm_input_ : Slot{Slot::kLstmH, (l - 1) * hdim};
      op.h = Slot{Slot::kLstmH, l * hdim};
      op.xh = NewBuffer(in_dim + hdim);
      op.gates = NewBuffer(4 * hdim);
      if (legacy_) {  // format 1/2: one joined matrix and one summed bias, as the GEMV reads them
        HYDRA_RETURN_IF_ERROR(LinearWeights(p, 4 * hdim, in_dim + hdim, false, &op.w));
        Emit(op);
      } else {
        HYDRA_RETURN_IF_ERROR(LstmWeights(p, in_dim, &op));
      }
      if (op.w.i8) PackRowSums([](Op& o) { return &std::get_if<LstmOp>(&o.params)->w; });
    }
    Slot e{Slot::kLstmH, (config_.lstm_layers - 1) * hdim};
    stage_ = Stage("heads");
    if (config_.post_lstm_dim > 0) {
      const Slot pe = NewBuffer(config_.post_lstm_dim);
      HYDRA_RETURN_IF_ERROR(
          Linear(kPostLstm, config_.post_lstm_dim, hdim, e, pe, Activation::kNone));
      e = pe;
    }
    const int ed = config_.embed_dim(), a = config_.action_dim;
    const AffineMap& am = config_.action_normalization;
    program_->action = NewBuffer(a);
    if (config_.gmm) {
      Slot z = e;
      int zd = ed;
      if (!config_.action_hidden.empty()) {
        const std::vector<int> inner(config_.action_hidden.begin(),
                                     config_.action_hidden.end() - 1);
        z = NewBuffer(config_.action_hidden.back());
        HYDRA_RETURN_IF_ERROR(
            Mlp("action", ed, inner, config_.action_hidden.back(), e, z, Activation::kRelu));
        zd = config_.action_hidden.back();
      }
      const int k = config_.gmm_modes;
      program_->gmm_means = NewBuffer(static_cast<size_t>(k) * a);
      program_->gmm_logits = NewBuffer(k);
      const bool relu_z = !config_.action_hidden.empty();
      const Slot means = am.empty() ? program_->gmm_means : NewBuffer(static_cast<size_t>(k) * a);
      HYDRA_RETURN_IF_ERROR(Linear(kGmmMean, k * a, zd, z, means, Activation::kTanh, relu_z));
      if (!am.empty()) Affine(am.offset.data(), am.scale.data(), a, k, means, program_->gmm_means);
      HYDRA_RETURN_IF_ERROR(
          Linear(kGmmLogits, k, zd, z, program_->gmm_logits, Activation::kNone, relu_z));
      GmmSelectOp op;
      op.means = program_->gmm_means;
      op.logits = program_->gmm_logits;
      op.out = program_->action;
      op.modes = k;
      op.action_dim = a;
      Emit(op);
    } else {
      const Slot action = am.empty() ? program_->action : NewBuffer(a);
      HYDRA_RETURN_IF_ERROR(
          Mlp("action", ed, config_.action_hidden, a, e, action, Activation::kTanh));
      if (!am.empty()) Affine(am.offset.data(), am.scale.data(), a, 1, action, program_->action);
    }
    if (config_.has_mode_head) {
      program_->mode_logits = NewBuffer(2);
      HYDRA_RETURN_IF_ERROR(
          Mlp("mode", ed, config_.mode_hidden, 2, e, program_->mode_logits, Activation::kNone));
    }
    return Status::Ok();
  }

  // An LSTM layer as PyTorch holds it (weight_ih [4H, in], weight_hh [4H, H]
  // of one dtype, f32 bias_ih and bias_hh), emitted with the GEMV's joined
  // [W_ih | W_hh] and b_ih + b_hh (summed in double, rounded once, as the
  // format 1/2 exporter did) packed. int8 halves must share their row scales.
  Status LstmWeights(const std::string& p, int in_dim, LstmOp* op) {
    const int rows = 4 * op->hidden, hidden = op->hidden;
    const TensorView *ih = nullptr, *hh = nullptr;
    const float *b_ih = nullptr, *b_hh = nullptr;
    HYDRA_RETURN_IF_ERROR(WeightTensor(p + kWeightIhSuffix, {rows, in_dim}, &ih, in_dim + hidden));
    HYDRA_RETURN_IF_ERROR(WeightTensor(p + kWeightHhSuffix, {rows, hidden}, &hh, in_dim + hidden));
    if (ih->dtype != hh->dtype)
      return Status(StatusCode::kUnsupported, "LSTM '" + p + "': weight_ih is " +
                                                  DTypeName(ih->dtype) + ", weight_hh " +
                                                  DTypeName(hh->dtype) + "; they must match");
    if (ih->dtype == DType::kI8)
      for (int r = 0; r < rows; ++r)
        if (ih->scales[r] != hh->scales[r])
          return Status(StatusCode::kUnsupported,
                        "LSTM '" + p + "': int8 weight_ih and weight_hh scales differ at row " +
                            std::to_string(r) + "; the joined gate rows need one scale each");
    HYDRA_RETURN_IF_ERROR(Weight(p + kBiasIhSuffix, {rows}, &b_ih));
    HYDRA_RETURN_IF_ERROR(Weight(p + kBiasHhSuffix, {rows}, &b_hh));
    Matrix& m = op->w;
    m.rows = rows;
    m.cols = in_dim + hidden;
    SetWeights(ih->dtype, ih->data, ih->scales, &m);  // marks the precision until bound
    if (m.i8) m.quant_scratch = NewBuffer(FloatsFor(m.cols));
    Emit(*op);
    const size_t at = LastOp();
    const DType dtype = ih->dtype;
    const size_t elem = DTypeSize(dtype);
    AddPack(
        elem * rows * m.cols, {Canonical{ih, ih->data}, Canonical{hh, hh->data}},
        [=](uint8_t* d) { JoinGateRows(dtype, rows, *ih, *hh, d); },
        [=](uint8_t* d) {
          Matrix& w = OpAt<LstmOp>(at).w;
          SetWeights(dtype, d, w.scale, &w);
        });
    AddPack(
        sizeof(float) * rows, {},
        [=](uint8_t* d) {
          float* b = reinterpret_cast<float*>(d);
          for (int r = 0; r < rows; ++r)
            b[r] = static_cast<float>(static_cast<double>(b_ih[r]) + static_cast<double>(b_hh[r]));
        },
        [=](uint8_t* d) { OpAt<LstmOp>(at).w.bias = reinterpret_cast<const float*>(d); });
    return Status::Ok();
  }

  // [a | b] row by row, in chunks whose source pages are given back as they
  // are copied (the joined gates are the largest packed weights).
  void JoinGateRows(DType dtype, int rows, const TensorView& a, const TensorView& b,
                    uint8_t* out) const {
    constexpr int kChunkRows = 256;
    const size_t elem = DTypeSize(dtype);
    const int a_cols = static_cast<int>(a.dims[1]), b_cols = static_cast<int>(b.dims[1]);
    const size_t a_row = elem * a_cols, b_row = elem * b_cols;
    for (int r0 = 0; r0 < rows; r0 += kChunkRows) {
      const int n = std::min(kChunkRows, rows - r0);
      const uint8_t* pa = static_cast<const uint8_t*>(a.data) + r0 * a_row;
      const uint8_t* pb = static_cast<const uint8_t*>(b.data) + r0 * b_row;
      uint8_t* po = out + r0 * (a_row + b_row);
      if (dtype == DType::kF32)
        JoinRows(n, a_cols, reinterpret_cast<const float*>(pa), b_cols,
                 reinterpret_cast<const float*>(pb), reinterpret_cast<float*>(po));
      else if (dtype == DType::kF16)
        JoinRows(n, a_cols, reinterpret_cast<const uint16_t*>(pa), b_cols,
                 reinterpret_cast<const uint16_t*>(pb), reinterpret_cast<uint16_t*>(po));
      else
        JoinRows(n, a_cols, reinterpret_cast<const int8_t*>(pa), b_cols,
                 reinterpret_cast<const int8_t*>(pb), reinterpret_cast<int8_t*>(po));
      blob_.ReleasePages(a, r0 * a_row, n * a_row);
      blob_.ReleasePages(b, r0 * b_row, n * b_row);
    }
  }

  Status SparseNet() {
    const int wd = config_.waypoint_dim();
    const Slot wn = NewBuffer(wd);
    HYDRA_RETURN_IF_ERROR(Mlp("sparse", config_.input_dim(), config_.sparse_hidden, wd, lstm_input_,
                              wn, Activation::kNone));
    const float *offset = nullptr, *scale = nullptr;
    HYDRA_RETURN_IF_ERROR(WaypointMap(wd, &offset, &scale));
    Slot w = wn;
    if (offset != nullptr) {
      w = NewBuffer(wd);
      Affine(offset, scale, wd, 1, wn, w);
    }
    program_->waypoint = NewBuffer(wd);
    WaypointOp op;
    op.in = w;
    op.out = program_->waypoint;
    op.dim = wd;
    Emit(op);
    return Status::Ok();
  }

  // The waypoint's unnormalization: the config's map; in blobs written before
  // the config held it, the tensors waypoint.mean (offset) and waypoint.std
  // (scale); none when neither is there.
  Status WaypointMap(int wd, const float** offset, const float** scale) {
    const AffineMap& m = config_.waypoint_normalization;
    if (!m.empty()) {
      *offset = m.offset.data();
      *scale = m.scale.data();
      return Status::Ok();
    }
    const std::string mean = std::string(kWaypointStats) + kMeanSuffix,
                      std = std::string(kWaypointStats) + kStdSuffix;
    if (blob_.Find(mean) == nullptr && blob_.Find(std) == nullptr) return Status::Ok();
    HYDRA_RETURN_IF_ERROR(Weight(mean, {wd}, offset));
    return Weight(std, {wd}, scale);
  }

  // An output into robot units (AffineOp).
  void Affine(const float* offset, const float* scale, int dim, int repeat, Slot in, Slot out) {
    AffineOp op;
    op.offset = offset;
    op.scale = scale;
    op.dim = dim;
    op.repeat = repeat;
    op.in = in;
    op.out = out;
    Emit(op);
  }

  const ModelConfig& config_;
  const Blob& blob_;
  const ProgramOptions& options_;
  Program* program_;
  Slot lstm_input_;  // x_t: the features and low-dim inputs, the LSTM's input
  int stage_ = 0;
  std::set<std::string> used_;
  const bool legacy_;  // format 1/2: the old kernel layouts
  std::vector<PackJob> packs_;
};

}  // namespace

PackedWeights::PackedWeights(size_t bytes) : bytes_(bytes) {
  constexpr size_t kHuge = size_t{2} << 20;
  if (bytes == 0) return;
  mapped_ = (bytes + kHuge - 1) / kHuge * kHuge;
  void* p = mmap(nullptr, mapped_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) {
    mapped_ = bytes_ = 0;
    return;
  }
  madvise(p, mapped_, MADV_HUGEPAGE);  // a hint: fine to fail
  data_ = static_cast<uint8_t*>(p);
}

PackedWeights::PackedWeights(PackedWeights&& other) noexcept { *this = std::move(other); }

PackedWeights& PackedWeights::operator=(PackedWeights&& other) noexcept {
  if (this != &other) {
    if (data_ != nullptr) munmap(data_, mapped_);
    data_ = std::exchange(other.data_, nullptr);
    bytes_ = std::exchange(other.bytes_, 0);
    mapped_ = std::exchange(other.mapped_, 0);
  }
  return *this;
}

PackedWeights::~PackedWeights() {
  if (data_ != nullptr) munmap(data_, mapped_);
}

const char* ConvKernelName(ConvKernel kernel) {
  switch (kernel) {
    case ConvKernel::kReferenceF32:
      return "conv f32 reference";
    case ConvKernel::kDirectF32:
      return "conv f32 direct";
    case ConvKernel::kWinogradF32:
      return "conv f32 winograd";
    case ConvKernel::kReferenceF16:
      return "conv f16 reference";
    case ConvKernel::kFp16:
      return "conv f16";
    case ConvKernel::kReferenceInt8:
      return "conv int8 reference";
    case ConvKernel::kGemmInt8:
      return "conv int8 gemm";
    case ConvKernel::kDirectInt8:
      return "conv int8 direct";
    case ConvKernel::kDirectInt7:
      return "conv int8 direct 7-bit";
    case ConvKernel::kReferenceBf16:
      return "conv bf16 reference";
    case ConvKernel::kBf16:
      return "conv bf16";
    case ConvKernel::kReferenceInt16:
      return "conv int16 reference";
    case ConvKernel::kInt16:
      return "conv int16 pixels";
  }
  return "?";
}

Status BuildProgram(const ModelConfig& config, const Blob& blob, const ProgramOptions& options,
                    Program* program) {
  *program = Program();
  HYDRA_RETURN_IF_ERROR(Builder(config, blob, options, program).Build());
  // StageTimes holds kMaxStages: a preprocess and an encoder stage per camera
  // at most, then low-dim preprocessing, the LSTM and the heads.
  static_assert(2 * kMaxCameras + 3 <= kMaxStages, "StageTimes must hold every stage");
  if (program->stage_names.size() > static_cast<size_t>(kMaxStages))
    return Status(StatusCode::kUnsupported,
                  "the network has " + std::to_string(program->stage_names.size()) +
                      " stages; this build times at most " + std::to_string(kMaxStages));
  return Status::Ok();
}

}  // namespace hydra
