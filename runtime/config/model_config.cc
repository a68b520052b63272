#include "hydra/model_config.h"

#include <set>

#include "config/affine_map.h"
#include "util/json.h"
#include "util/json_fields.h"
#include "util/status_macros.h"

namespace hydra {
namespace {

using json::FieldError;
using json::Fields;

Status ChannelOrder(Fields& f, const std::string& key, std::string* out) {
  HYDRA_RETURN_IF_ERROR(f.String(key, out));
  if (*out != "rgb" && *out != "bgr") return FieldError(f.Name(key), "must be \"rgb\" or \"bgr\"");
  return Status::Ok();
}

Status ParseResize(const json::Value& v, const std::string& where, CameraConfig* c) {
  if (!v.is_object()) return FieldError(where, "must be an object or null");
  Fields f(v, where + ".");
  HYDRA_RETURN_IF_ERROR(f.Int("height", 1, 4096, &c->resize_height));
  HYDRA_RETURN_IF_ERROR(f.Int("width", 1, 4096, &c->resize_width));
  std::string interpolation;
  HYDRA_RETURN_IF_ERROR(f.String("interpolation", &interpolation));
  if (interpolation != "linear" && interpolation != "area")
    return FieldError(f.Name("interpolation"), "must be \"linear\" or \"area\"");
  c->resize_area = interpolation == "area";
  if (c->resize_area && (c->height % c->resize_height != 0 || c->width % c->resize_width != 0))
    return FieldError(f.Name("interpolation"), "\"area\" needs an integer downscale, but " +
                                                   std::to_string(c->height) + "x" +
                                                   std::to_string(c->width) + " -> " +
                                                   std::to_string(c->resize_height) + "x" +
                                                   std::to_string(c->resize_width) + " is not one");
  return f.NoUnknown();
}

Status ParseCamera(const json::Value& v, const std::string& where, CameraConfig* c) {
  if (!v.is_object()) return FieldError(where, "must be an object");
  Fields f(v, where + ".");
  HYDRA_RETURN_IF_ERROR(f.String("name", &c->name));
  HYDRA_RETURN_IF_ERROR(f.Int("height", 1, 4096, &c->height));
  HYDRA_RETURN_IF_ERROR(f.Int("width", 1, 4096, &c->width));
  if (const json::Value* resize = f.Get("resize"); resize != nullptr && !resize->is_null())
    HYDRA_RETURN_IF_ERROR(ParseResize(*resize, f.Name("resize"), c));
  HYDRA_RETURN_IF_ERROR(f.Int("crop_height", 32, c->scaled_height(), &c->crop_height));
  HYDRA_RETURN_IF_ERROR(f.Int("crop_width", 32, c->scaled_width(), &c->crop_width));
  std::string frame, model;
  HYDRA_RETURN_IF_ERROR(ChannelOrder(f, "frame_channels", &frame));
  HYDRA_RETURN_IF_ERROR(ChannelOrder(f, "model_channels", &model));
  c->swap_channels = frame != model;
  c->frame_bgr = frame == "bgr";
  c->model_bgr = model == "bgr";
  return f.NoUnknown();
}

Status ParseLowDim(const json::Value& v, const std::string& where, LowDimConfig* d) {
  if (!v.is_object()) return FieldError(where, "must be an object");
  Fields f(v, where + ".");
  HYDRA_RETURN_IF_ERROR(f.String("name", &d->name));
  HYDRA_RETURN_IF_ERROR(f.Int("dim", 1, 4096, &d->dim));
  return f.NoUnknown();
}

// "input_normalization": {low-dim name: map}, absent or {} for none.
Status ParseInputNormalization(const json::Value* v, ModelConfig* c) {
  if (v == nullptr) return Status::Ok();
  if (!v->is_object())
    return FieldError("input_normalization", "must be an object {low-dim input: {offset, scale}}");
  for (const auto& [name, map] : v->members()) {
    const std::string where = "input_normalization." + name;
    LowDimConfig* d = nullptr;
    for (LowDimConfig& x : c->low_dim)
      if (x.name == name) d = &x;
    if (d == nullptr) return FieldError(where, "names no low-dim input");
    HYDRA_RETURN_IF_ERROR(ParseAffineMap(map, where, d->dim, &d->normalization));
  }
  return Status::Ok();
}

// An output's map `key` of `dim` values: absent or null for none; `present`: the output exists.
Status ParseOutputNormalization(Fields& f, const std::string& key, int dim, bool present,
                                AffineMap* out) {
  const json::Value* v = f.Get(key);
  if (v == nullptr || v->is_null()) return Status::Ok();
  if (!present) return FieldError(key, "is set but the model has no SparseNet");
  return ParseAffineMap(*v, key, dim, out);
}

}  // namespace

int ModelConfig::input_dim() const {
  int n = static_cast<int>(cameras.size()) * camera_feature_dim();
  for (const auto& d : low_dim) n += d.dim;
  return n;
}

namespace {

// The inputs: cameras, low-dim inputs and the feature order naming each once.
Status ParseInputs(Fields& f, ModelConfig* c) {
  const json::Value* cams = f.Get("cameras");
  if (cams == nullptr || !cams->is_array() || cams->items().size() > kMaxCameras)
    return FieldError("cameras", "must be a list of at most 4 cameras");
  for (size_t i = 0; i < cams->items().size(); ++i) {
    CameraConfig cam;
    HYDRA_RETURN_IF_ERROR(
        ParseCamera(cams->items()[i], "cameras[" + std::to_string(i) + "]", &cam));
    c->cameras.push_back(cam);
  }
  const json::Value* low = f.Get("low_dim");
  if (low == nullptr || !low->is_array() || low->items().size() > kMaxLowDim)
    return FieldError("low_dim", "must be a list of at most 16 inputs");
  for (size_t i = 0; i < low->items().size(); ++i) {
    LowDimConfig d;
    HYDRA_RETURN_IF_ERROR(ParseLowDim(low->items()[i], "low_dim[" + std::to_string(i) + "]", &d));
    c->low_dim.push_back(d);
  }
  const json::Value* order = f.Get("feature_order");
  if (order == nullptr || !order->is_array()) return FieldError("feature_order", "must be a list");
  std::multiset<std::string> want, got;
  for (const auto& cam : c->cameras) want.insert(cam.name);
  for (const auto& d : c->low_dim) want.insert(d.name);
  for (const auto& n : order->items()) {
    if (!n.is_string()) return FieldError("feature_order", "must list names");
    c->feature_order.push_back(n.as_string());
    got.insert(n.as_string());
  }
  if (std::set<std::string>(want.begin(), want.end()).size() != want.size())
    return FieldError("cameras/low_dim", "have duplicate names");
  if (want != got)
    return FieldError("feature_order", "must name every camera and low-dim input exactly once");
  return Status::Ok();
}

// The network's sizes, heads, reset period and normalization.
Status ParseNetwork(Fields& f, ModelConfig* c) {
  HYDRA_RETURN_IF_ERROR(f.Bool("shared_trunk", &c->shared_trunk));
  HYDRA_RETURN_IF_ERROR(f.Float("image_scale", 0.0, 1.0, &c->image_scale));
  HYDRA_RETURN_IF_ERROR(f.Int("num_keypoints", 1, 1024, &c->num_keypoints));
  HYDRA_RETURN_IF_ERROR(f.Float("keypoint_temperature", 0.0, 1e6, &c->keypoint_temperature));
  HYDRA_RETURN_IF_ERROR(f.Int("keypoint_feature_dim", 0, 16384, &c->keypoint_feature_dim));
  HYDRA_RETURN_IF_ERROR(f.Int("lstm_layers", 1, 8, &c->lstm_layers));
  HYDRA_RETURN_IF_ERROR(f.Int("lstm_hidden", 1, 16384, &c->lstm_hidden));
  HYDRA_RETURN_IF_ERROR(f.Int("post_lstm_dim", 0, 16384, &c->post_lstm_dim));
  HYDRA_RETURN_IF_ERROR(f.Int("action_dim", 1, 16, &c->action_dim));
  HYDRA_RETURN_IF_ERROR(f.Widths("action_hidden", false, &c->action_hidden, nullptr));
  std::string head;
  HYDRA_RETURN_IF_ERROR(f.String("action_head", &head));
  if (head != "deterministic" && head != "gmm")
    return FieldError("action_head", "must be \"deterministic\" or \"gmm\"");
  c->gmm = head == "gmm";
  HYDRA_RETURN_IF_ERROR(f.Int("gmm_modes", 1, 32, &c->gmm_modes));
  HYDRA_RETURN_IF_ERROR(f.Widths("mode_hidden", true, &c->mode_hidden, &c->has_mode_head));
  HYDRA_RETURN_IF_ERROR(f.Widths("sparse_hidden", true, &c->sparse_hidden, &c->has_sparse_head));
  HYDRA_RETURN_IF_ERROR(f.Bool("waypoint_gripper", &c->waypoint_gripper));
  HYDRA_RETURN_IF_ERROR(f.Int("reset_every", 1, 1000000, &c->reset_every));
  bool train_random_crop = false;  // training-only; read so that it is validated
  HYDRA_RETURN_IF_ERROR(f.Bool("train_random_crop", &train_random_crop));
  HYDRA_RETURN_IF_ERROR(ParseInputNormalization(f.Get("input_normalization"), c));
  HYDRA_RETURN_IF_ERROR(ParseOutputNormalization(f, "action_normalization", c->action_dim, true,
                                                 &c->action_normalization));
  HYDRA_RETURN_IF_ERROR(ParseOutputNormalization(f, "waypoint_normalization", c->waypoint_dim(),
                                                 c->has_sparse_head, &c->waypoint_normalization));
  return Status::Ok();
}

}  // namespace

Status ModelConfig::FromJson(std::string_view text, ModelConfig* out) {
  json::Value root;
  Status s = json::Parse(text, &root);
  if (!s.ok()) return Status(StatusCode::kInvalidArgument, "config: " + s.message());
  if (!root.is_object()) return FieldError("(root)", "must be an object");
  ModelConfig c;
  Fields f(root, "");
  std::string format;
  HYDRA_RETURN_IF_ERROR(f.String("format", &format));
  if (format != "hydra-policy")
    return FieldError("format", "is \"" + format + "\", expected \"hydra-policy\"");

  HYDRA_RETURN_IF_ERROR(ParseInputs(f, &c));
  HYDRA_RETURN_IF_ERROR(ParseNetwork(f, &c));
  HYDRA_RETURN_IF_ERROR(f.NoUnknown());

  if (c.shared_trunk)
    for (const auto& cam : c.cameras)
      if (cam.crop_height != c.cameras[0].crop_height || cam.crop_width != c.cameras[0].crop_width)
        return FieldError("shared_trunk", "needs the same crop size for every camera");
  if (c.input_dim() <= 0) return FieldError("cameras/low_dim", "give an empty step input");
  *out = std::move(c);
  return Status::Ok();
}

}  // namespace hydra
