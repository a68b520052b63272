#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "net/program.h"
#include "preprocess/frame_preprocess.h"
#include "util/status_macros.h"

namespace hydra {
namespace {

class Builder {
 public:
  Builder(const ModelConfig& c, const Blob& blob, const ProgramOptions& o, Program* p)
      : c_(c), blob_(blob), o_(o), p_(p) {}

  Status Build() {
    x_ = NewBuffer(c_.input_dim());
    p_->x = x_;
    HYDRA_RETURN_IF_ERROR(Encoders());
    HYDRA_RETURN_IF_ERROR(DenseNet());
    if (c_.has_sparse_head) HYDRA_RETURN_IF_ERROR(SparseNet());
    for (const auto& t : blob_.tensors())
      if (!used_.count(t.name))
        return Status(StatusCode::kInvalidArgument,
                      "tensor '" + t.name + "' is in the blob but not used by its config");
    return Status::Ok();
  }

 private:
  Slot NewBuffer(size_t floats) {
    p_->buffer_floats.push_back(floats);
    return Slot{static_cast<int>(p_->buffer_floats.size()) - 1, 0};
  }
  int Stage(const std::string& name) {
    for (size_t i = 0; i < p_->stage_names.size(); ++i)
      if (p_->stage_names[i] == name) return static_cast<int>(i);
    p_->stage_names.push_back(name);
    return static_cast<int>(p_->stage_names.size()) - 1;
  }
  template <class P>
  void Emit(const P& params) {
    p_->ops.push_back(Op{stage_, params});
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
    if (used_.insert(name).second) p_->weight_bytes += t->bytes + 4 * t->scale_count;
    *out = t;
    return Status::Ok();
  }

  static Status CheckFinite(const std::string& name, const float* v, int64_t n) {
    for (int64_t i = 0; i < n; ++i)
      if (!std::isfinite(v[i]))
        return Status(StatusCode::kInvalidArgument, "tensor '" + name + "' holds " +
                                                        (std::isnan(v[i]) ? "NaN" : "Inf") +
                                                        " at element " + std::to_string(i));
    return Status::Ok();
  }

  // IEEE half: an exponent of all ones is Inf (zero mantissa) or NaN.
  static Status CheckFiniteHalf(const std::string& name, const uint16_t* v, int64_t n) {
    for (int64_t i = 0; i < n; ++i)
      if ((v[i] & 0x7C00u) == 0x7C00u)
        return Status(StatusCode::kInvalidArgument, "tensor '" + name + "' holds " +
                                                        ((v[i] & 0x3FFu) ? "NaN" : "Inf") +
                                                        " at element " + std::to_string(i));
    return Status::Ok();
  }

  // An int8 row scale must be finite, > 0 and small enough that the row's
  // largest int32 accumulation (127 * 255 per column) times it stays a finite
  // float: then an input with |x| <= 255 cannot overflow the output.
  static Status CheckScales(const std::string& name, const TensorView& t) {
    const int64_t cols = t.numel() / t.dims[0];
    const double bound = std::numeric_limits<float>::max() / (127.0 * 255.0 * cols);
    for (size_t i = 0; i < t.scale_count; ++i)
      if (!(t.scales[i] > 0.f) || !(t.scales[i] <= bound)) {
        char text[160];
        std::snprintf(text, sizeof text,
                      "has scale %g at row %zu; int8 scales must be in (0, %.3g] (FLT_MAX / "
                      "(127 * 255 * %lld columns))",
                      t.scales[i], i, bound, static_cast<long long>(cols));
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
    HYDRA_RETURN_IF_ERROR(CheckFinite(name, t->f32(), t->numel()));
    *out = t->f32();
    return Status::Ok();
  }

  // A weight matrix (2-d) or blocked conv weight (4-d): f32 or f16, all
  // finite, or int8 with one bounded positive scale per row.
  Status Weights(const std::string& name, std::vector<int64_t> dims, Matrix* m) {
    const TensorView* t = nullptr;
    HYDRA_RETURN_IF_ERROR(Lookup(name, dims, &t));
    if (t->dtype == DType::kF32) {
      HYDRA_RETURN_IF_ERROR(CheckFinite(name, t->f32(), t->numel()));
      m->f32 = t->f32();
      return Status::Ok();
    }
    if (t->dtype == DType::kF16) {
      m->f16 = static_cast<const uint16_t*>(t->data);
      HYDRA_RETURN_IF_ERROR(CheckFiniteHalf(name, m->f16, t->numel()));
      return Status::Ok();
    }
    if (t->dtype != DType::kI8 || t->quant_axis != 0)
      return Status(StatusCode::kUnsupported,
                    "tensor '" + name + "' is " + DTypeName(t->dtype) +
                        "; weight matrices must be f32, f16 or int8 per row");
    HYDRA_RETURN_IF_ERROR(CheckScales(name, *t));
    m->i8 = static_cast<const int8_t*>(t->data);
    m->scale = t->scales;
    return Status::Ok();
  }

  // A rows x cols linear map `name` (.weight, .bias); int8 gets its row sums
  // and a scratch for the quantized input.
  Status LinearWeights(const std::string& name, int rows, int cols, bool relu_input, Matrix* m) {
    m->rows = rows;
    m->cols = cols;
    m->unsigned_input = relu_input;
    HYDRA_RETURN_IF_ERROR(Weights(name + ".weight", {rows, cols}, m));
    HYDRA_RETURN_IF_ERROR(Weight(name + ".bias", {rows}, &m->bias));
    if (m->i8) {
      m->row_sums = RowSums(m->i8, rows, cols);
      m->quant_scratch = NewBuffer(FloatsFor(cols));
    }
    return Status::Ok();
  }

  // Row sums of an int8 matrix (for the unsigned-activation VNNI trick).
  const int32_t* RowSums(const int8_t* w, int rows, int cols) {
    std::vector<int32_t> sums(rows, 0);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) sums[i] += w[static_cast<size_t>(i) * cols + j];
    p_->row_sums.push_back(std::move(sums));
    return p_->row_sums.back().data();
  }

  static size_t FloatsFor(size_t bytes) { return (bytes + 3) / 4; }

  Status Conv(const std::string& name, ConvShape s, Slot in, Slot residual, bool relu, Slot* out) {
    // f32 and f16 weights are blocked, [Cout / 16, k, k, Cin * 16]; int8 ones [Cout, k, k, Cin
    // padded to 4] (kernels.h).
    const TensorView* t = blob_.Find(name + ".weight");
    const bool int8 = t != nullptr && t->dtype == DType::kI8;
    if (!int8 &&
        (s.out_channels % kConvBlock != 0 || s.kernel * s.in_channels > fast::kDirectConvMaxRow))
      return Status(StatusCode::kUnsupported,
                    "conv '" + name + "': " + std::to_string(s.in_channels) + " -> " +
                        std::to_string(s.out_channels) + " channels, kernel " +
                        std::to_string(s.kernel) +
                        "; f32 and f16 convs need Cout a multiple of 16 and kernel * Cin <= 1536");
    Matrix m;
    HYDRA_RETURN_IF_ERROR(
        Weights(name + ".weight",
                int8 ? std::vector<int64_t>{s.out_channels, s.kernel, s.kernel, s.int8_channels()}
                     : std::vector<int64_t>{s.out_channels / kConvBlock, s.kernel, s.kernel,
                                            s.in_channels * kConvBlock},
                &m));
    ConvOp op;
    op.shape = s;
    op.weight = m.f32;
    op.hweight = m.f16;
    op.qweight = m.i8;
    op.scale = m.scale;
    HYDRA_RETURN_IF_ERROR(Weight(name + ".bias", {s.out_channels}, &op.bias));
    *out = NewBuffer(static_cast<size_t>(s.out_channels) * s.out_columns());
    op.relu = relu;
    op.in = in;
    op.residual = residual;
    op.out = *out;
    if (op.qweight) op.scratch = NewBuffer(FloatsFor(fast::ConvInt8ScratchBytes(s)));
    if (op.hweight)
      op.scratch = NewBuffer(FloatsFor(sizeof(uint16_t) * s.in_channels * s.in_pixels()));
    if (op.weight && o_.fast_kernels && fast::WinogradSuits(s)) {
      std::vector<float>& u = p_->winograd.emplace_back(fast::WinogradWeightFloats(s));
      fast::WinogradWeights(s, op.weight, u.data());
      p_->weight_bytes += sizeof(float) * u.size();
      op.winograd = u.data();
      op.scratch = NewBuffer(fast::WinogradScratchFloats(s) * o_.workers);
    }
    Emit(op);
    return Status::Ok();
  }

  // ResNet-18 trunk `trunk` run once over `cams` (a batch: the cameras of a
  // shared trunk), then SpatialSoftmax [+ Linear + ReLU] per camera into x_t
  // at x_offset[camera].
  Status EncoderPass(int trunk, const std::vector<int>& cams, const std::vector<int>& x_offset) {
    const int nb = static_cast<int>(cams.size());
    const CameraConfig& c0 = c_.cameras[cams[0]];
    const std::string p = "encoder" + std::to_string(trunk);
    const size_t plane = size_t{1} * c0.crop_height * c0.crop_width;
    const Slot image = NewBuffer(3 * nb * plane);  // NHWC, like every feature map
    std::string names;
    for (int b = 0; b < nb; ++b) {
      const CameraConfig& cc = c_.cameras[cams[b]];
      names += (b ? "+" : "") + cc.name;
      stage_ = Stage("preprocess:" + cc.name);
      PreprocessOp op;
      op.camera = cams[b];
      op.out = Slot{image.buffer, static_cast<int>(b * 3 * plane)};
      op.scratch = NewBuffer(PreprocessScratchFloats(cc));
      Emit(op);
    }
    stage_ = Stage("encoder:" + names);
    int h = c0.crop_height, w = c0.crop_width;
    Slot cur;
    ConvShape s{3, h, w, 64, 7, 2, 3, nb};
    HYDRA_RETURN_IF_ERROR(Conv(p + ".trunk.conv1", s, image, Slot{}, true, &cur));
    h = s.out_height();
    w = s.out_width();
    {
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
      cur = pooled;
      h = ph;
      w = pw;
    }
    int ch = 64;
    for (int layer = 1; layer <= 4; ++layer) {
      const int out_ch = 64 << (layer - 1);
      for (int block = 0; block < 2; ++block) {
        const std::string bp =
            p + ".trunk.layer" + std::to_string(layer) + "." + std::to_string(block);
        const int stride = (layer > 1 && block == 0) ? 2 : 1;
        Slot shortcut = cur;
        ConvShape s1{ch, h, w, out_ch, 3, stride, 1, nb};
        if (stride != 1 || ch != out_ch) {
          ConvShape sd{ch, h, w, out_ch, 1, stride, 0, nb};
          HYDRA_RETURN_IF_ERROR(Conv(bp + ".downsample", sd, cur, Slot{}, false, &shortcut));
        }
        Slot mid, out;
        HYDRA_RETURN_IF_ERROR(Conv(bp + ".conv1", s1, cur, Slot{}, true, &mid));
        ConvShape s2{out_ch, s1.out_height(), s1.out_width(), out_ch, 3, 1, 1, nb};
        HYDRA_RETURN_IF_ERROR(Conv(bp + ".conv2", s2, mid, shortcut, true, &out));
        cur = out;
        ch = out_ch;
        h = s2.out_height();
        w = s2.out_width();
      }
    }
    const int k = c_.num_keypoints;
    const float *kw = nullptr, *kb = nullptr;
    HYDRA_RETURN_IF_ERROR(Weight(p + ".keypoints.weight", {k, 512}, &kw));
    HYDRA_RETURN_IF_ERROR(Weight(p + ".keypoints.bias", {k}, &kb));
    const bool feature = c_.keypoint_feature_dim > 0;
    for (int b = 0; b < nb; ++b) {
      const Slot x_slot{x_.buffer, x_offset[cams[b]]};
      const Slot kp = feature ? NewBuffer(2 * k) : x_slot;
      SpatialSoftmaxOp op;
      op.weight = kw;
      op.bias = kb;
      op.in = Slot{cur.buffer, b * h * w * 512};
      op.out = kp;
      op.channels = 512;
      op.height = h;
      op.width = w;
      op.keypoints = k;
      op.scratch = NewBuffer(static_cast<size_t>(k) * h * w);
      Emit(op);
      if (feature)
        HYDRA_RETURN_IF_ERROR(
            Linear(p + ".feature", c_.keypoint_feature_dim, 2 * k, kp, x_slot, Activation::kRelu));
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
    return Status::Ok();
  }

  // Linear layers with ReLU between them; the last layer gets `last_act`.
  Status Mlp(const std::string& prefix, int in_dim, const std::vector<int>& hidden, int out_dim,
             Slot in, Slot out, Activation last_act) {
    int d = in_dim;
    Slot cur = in;
    for (size_t j = 0; j < hidden.size(); ++j) {
      const Slot next = NewBuffer(hidden[j]);
      HYDRA_RETURN_IF_ERROR(Linear(prefix + "." + std::to_string(j), hidden[j], d, cur, next,
                                   Activation::kRelu, j > 0));
      cur = next;
      d = hidden[j];
    }
    return Linear(prefix + "." + std::to_string(hidden.size()), out_dim, d, cur, out, last_act,
                  !hidden.empty());
  }

  Status Encoders() {
    // x_t offsets in feature_order
    std::vector<int> cam_offset(c_.cameras.size()), low_offset(c_.low_dim.size());
    int offset = 0;
    for (const std::string& name : c_.feature_order) {
      for (size_t i = 0; i < c_.cameras.size(); ++i)
        if (c_.cameras[i].name == name) {
          cam_offset[i] = offset;
          offset += c_.camera_feature_dim();
        }
      for (size_t i = 0; i < c_.low_dim.size(); ++i)
        if (c_.low_dim[i].name == name) {
          low_offset[i] = offset;
          offset += c_.low_dim[i].dim;
        }
    }
    if (c_.shared_trunk && !c_.cameras.empty()) {
      std::vector<int> all(c_.cameras.size());
      for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
      HYDRA_RETURN_IF_ERROR(EncoderPass(0, all, cam_offset));
    } else {
      for (size_t i = 0; i < c_.cameras.size(); ++i)
        HYDRA_RETURN_IF_ERROR(EncoderPass(static_cast<int>(i), {static_cast<int>(i)}, cam_offset));
    }
    for (size_t i = 0; i < c_.low_dim.size(); ++i) {
      stage_ = Stage("preprocess:low_dim");
      LowDimOp op;
      op.input = static_cast<int>(i);
      op.out = Slot{x_.buffer, low_offset[i]};
      op.dim = c_.low_dim[i].dim;
      Emit(op);
    }
    return Status::Ok();
  }

  Status DenseNet() {
    stage_ = Stage("lstm");
    const int hdim = c_.lstm_hidden;
    for (int l = 0; l < c_.lstm_layers; ++l) {
      const int in_dim = l == 0 ? c_.input_dim() : hdim;
      const std::string p = "lstm." + std::to_string(l);
      LstmOp op;
      HYDRA_RETURN_IF_ERROR(LinearWeights(p, 4 * hdim, in_dim + hdim, false, &op.w));
      op.layer = l;
      op.hidden = hdim;
      op.in = l == 0 ? x_ : Slot{Slot::kLstmH, (l - 1) * hdim};
      op.h = Slot{Slot::kLstmH, l * hdim};
      op.xh = NewBuffer(in_dim + hdim);
      op.gates = NewBuffer(4 * hdim);
      Emit(op);
    }
    Slot e{Slot::kLstmH, (c_.lstm_layers - 1) * hdim};
    stage_ = Stage("heads");
    if (c_.post_lstm_dim > 0) {
      const Slot pe = NewBuffer(c_.post_lstm_dim);
      HYDRA_RETURN_IF_ERROR(Linear("post_lstm", c_.post_lstm_dim, hdim, e, pe, Activation::kNone));
      e = pe;
    }
    const int ed = c_.embed_dim(), a = c_.action_dim;
    p_->action = NewBuffer(a);
    if (c_.gmm) {
      Slot z = e;
      int zd = ed;
      if (!c_.action_hidden.empty()) {
        const std::vector<int> inner(c_.action_hidden.begin(), c_.action_hidden.end() - 1);
        z = NewBuffer(c_.action_hidden.back());
        HYDRA_RETURN_IF_ERROR(
            Mlp("action", ed, inner, c_.action_hidden.back(), e, z, Activation::kRelu));
        zd = c_.action_hidden.back();
      }
      const int k = c_.gmm_modes;
      p_->gmm_means = NewBuffer(static_cast<size_t>(k) * a);
      p_->gmm_logits = NewBuffer(k);
      const bool relu_z = !c_.action_hidden.empty();
      HYDRA_RETURN_IF_ERROR(
          Linear("action.mean", k * a, zd, z, p_->gmm_means, Activation::kTanh, relu_z));
      HYDRA_RETURN_IF_ERROR(
          Linear("action.logits", k, zd, z, p_->gmm_logits, Activation::kNone, relu_z));
      GmmSelectOp op;
      op.means = p_->gmm_means;
      op.logits = p_->gmm_logits;
      op.out = p_->action;
      op.modes = k;
      op.action_dim = a;
      Emit(op);
    } else {
      HYDRA_RETURN_IF_ERROR(
          Mlp("action", ed, c_.action_hidden, a, e, p_->action, Activation::kTanh));
    }
    if (c_.has_mode_head) {
      p_->mode_logits = NewBuffer(2);
      HYDRA_RETURN_IF_ERROR(
          Mlp("mode", ed, c_.mode_hidden, 2, e, p_->mode_logits, Activation::kNone));
    }
    return Status::Ok();
  }

  Status SparseNet() {
    const int wd = c_.waypoint_dim();
    const Slot wn = NewBuffer(wd);
    HYDRA_RETURN_IF_ERROR(
        Mlp("sparse", c_.input_dim(), c_.sparse_hidden, wd, x_, wn, Activation::kNone));
    const float *mean = nullptr, *std = nullptr;
    HYDRA_RETURN_IF_ERROR(Weight("waypoint.mean", {wd}, &mean));
    HYDRA_RETURN_IF_ERROR(Weight("waypoint.std", {wd}, &std));
    p_->waypoint = NewBuffer(wd);
    WaypointOp op;
    op.mean = mean;
    op.std = std;
    op.in = wn;
    op.out = p_->waypoint;
    op.dim = wd;
    Emit(op);
    return Status::Ok();
  }

  const ModelConfig& c_;
  const Blob& blob_;
  const ProgramOptions& o_;
  Program* p_;
  Slot x_;
  int stage_ = 0;
  std::set<std::string> used_;
};

}  // namespace

Status BuildProgram(const ModelConfig& config, const Blob& blob, const ProgramOptions& options,
                    Program* program) {
  *program = Program();
  return Builder(config, blob, options, program).Build();
}

}  // namespace hydra
