#include "app/reference_inputs.h"

#include <algorithm>
#include <random>

#include "util/json.h"
#include "util/status_macros.h"

namespace hydra::tools {
namespace {

Status ShapeError(const std::string& name, const TensorView& t, const std::string& want) {
  return Status(StatusCode::kInvalidArgument, "reference tensor '" + name + "' is " +
                                                  DTypeName(t.dtype) + " " + t.ShapeString() +
                                                  ", the policy needs " + want);
}

constexpr const char* kOutputs[] = {"action", "mode_logits", "waypoint", "gmm_means", "gmm_logits"};

Status MetadataError(const std::string& what) {
  return Status(StatusCode::kCorrupt, "reference metadata " + what);
}

std::string Joined(const std::vector<std::string>& names) {
  std::string s = "[";
  for (size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s + "]";
}

// The metadata list `key`: names, sorted, none repeated.
Status Names(const json::Value& meta, const char* key, std::vector<std::string>* out) {
  const json::Value* v = meta.Find(key);
  if (v == nullptr || !v->is_array())
    return MetadataError(std::string("'") + key + "' must be a list of names");
  for (const json::Value& item : v->items()) {
    if (!item.is_string() || item.as_string().empty())
      return MetadataError(std::string("'") + key + "' holds a non-name");
    if (!out->empty() && !(out->back() < item.as_string()))
      return MetadataError(std::string("'") + key + "' is not sorted or repeats '" +
                           item.as_string() + "'");
    out->push_back(item.as_string());
  }
  return Status::Ok();
}

// The metadata JSON against the tensors (`ticks` rows each) and the policy:
// exactly the exporter's keys, ticks, the reset ticks the policy will use,
// its inputs, and the outputs recorded.
Status CheckMetadata(const json::Value& meta, const Blob& blob, const ModelConfig& config,
                     int ticks) {
  for (const auto& m : meta.members()) {
    bool known = false;
    for (const char* k :
         {"format", "ticks", "reset_every", "resets", "inputs", "outputs", "source"})
      known = known || m.first == k;
    if (!known) return MetadataError("has an unknown key '" + m.first + "'");
  }
  const json::Value* t = meta.Find("ticks");
  if (t == nullptr || !json::IsIntegerIn(*t, ticks, ticks))
    return MetadataError("'ticks' must be " + std::to_string(ticks) +
                         ", the tensors' first dimension");
  const json::Value* every = meta.Find("reset_every");
  if (every == nullptr || !json::IsIntegerIn(*every, config.reset_every, config.reset_every))
    return MetadataError("'reset_every' must be the policy's " +
                         std::to_string(config.reset_every));
  const json::Value* resets = meta.Find("resets");
  const size_t want_resets = (static_cast<size_t>(ticks) + config.reset_every - 1) /
                             static_cast<size_t>(config.reset_every);
  if (resets == nullptr || !resets->is_array() || resets->items().size() != want_resets)
    return MetadataError("'resets' must list the " + std::to_string(want_resets) +
                         " reset ticks 0, " + std::to_string(config.reset_every) + ", ... below " +
                         std::to_string(ticks));
  for (size_t i = 0; i < want_resets; ++i) {
    const double at = static_cast<double>(i) * config.reset_every;
    if (!json::IsIntegerIn(resets->items()[i], at, at))
      return MetadataError("'resets' entry " + std::to_string(i) + " must be tick " +
                           std::to_string(static_cast<size_t>(at)));
  }
  const json::Value* source = meta.Find("source");
  if (source == nullptr || !source->is_string()) return MetadataError("'source' must be a string");

  std::vector<std::string> inputs, outputs, policy_inputs;
  HYDRA_RETURN_IF_ERROR(Names(meta, "inputs", &inputs));
  HYDRA_RETURN_IF_ERROR(Names(meta, "outputs", &outputs));
  for (const CameraConfig& c : config.cameras) policy_inputs.push_back(c.name);
  for (const LowDimConfig& d : config.low_dim) policy_inputs.push_back(d.name);
  std::sort(policy_inputs.begin(), policy_inputs.end());
  if (inputs != policy_inputs)
    return MetadataError("'inputs' " + Joined(inputs) + " are not the policy's inputs " +
                         Joined(policy_inputs));
  for (const std::string& o : outputs) {
    bool known = false;
    for (const char* k : kOutputs) known = known || o == k;
    if (!known) return MetadataError("'outputs' names an unknown output '" + o + "'");
    if (blob.Find("out." + o) == nullptr)
      return MetadataError("'outputs' lists '" + o + "' but there is no tensor 'out." + o + "'");
  }
  // Every tensor is a listed input or output, one row per tick.
  for (const TensorView& tensor : blob.tensors()) {
    const std::string& n = tensor.name;
    const bool obs = n.compare(0, 4, "obs.") == 0, out = n.compare(0, 4, "out.") == 0;
    const std::vector<std::string>& listed = obs ? inputs : outputs;
    if ((!obs && !out) || !std::binary_search(listed.begin(), listed.end(), n.substr(4)))
      return MetadataError("does not list tensor '" + n + "'");
    if (tensor.rank < 1 || tensor.dims[0] != ticks)
      return MetadataError("'ticks' is " + std::to_string(ticks) + " but tensor '" + n + "' is " +
                           tensor.ShapeString());
    if (out && tensor.dtype != DType::kF32)
      return MetadataError("output tensor '" + n + "' is " + DTypeName(tensor.dtype) + ", not f32");
  }
  return Status::Ok();
}

}  // namespace

Status ReferenceInputs::Open(const std::string& path, const ModelConfig& config,
                             std::unique_ptr<ReferenceInputs>* out) {
  std::unique_ptr<Blob> blob;
  HYDRA_RETURN_IF_ERROR(Blob::Open(path, &blob));
  const Status s = FromBlob(std::move(blob), config, out);
  return s.ok() ? s : Status(s.code(), path + ": " + s.message());
}

Status ReferenceInputs::FromBlob(std::unique_ptr<Blob> blob, const ModelConfig& config,
                                 std::unique_ptr<ReferenceInputs>* out) {
  auto r = std::unique_ptr<ReferenceInputs>(new ReferenceInputs());
  r->config_ = &config;
  r->blob_ = std::move(blob);
  json::Value meta;
  HYDRA_RETURN_IF_ERROR(json::Parse(r->blob_->config_json(), &meta));
  const json::Value* format = meta.Find("format");
  if (format == nullptr || !format->is_string() || format->as_string() != "hydra-reference")
    return Status(StatusCode::kInvalidArgument, "not a hydra-reference file");
  r->ticks_ = -1;
  auto tick_count = [&](const std::string& name, const TensorView& t) -> Status {
    if (r->ticks_ < 0) r->ticks_ = static_cast<int>(t.dims[0]);
    if (t.dims[0] != r->ticks_)
      return Status(StatusCode::kInvalidArgument,
                    "reference tensor '" + name + "' has " + std::to_string(t.dims[0]) +
                        " ticks, others have " + std::to_string(r->ticks_));
    return Status::Ok();
  };
  for (const CameraConfig& cam : config.cameras) {
    const std::string name = "obs." + cam.name;
    const TensorView* t = r->blob_->Find(name);
    const std::string want =
        "u8 [T, " + std::to_string(cam.height) + ", " + std::to_string(cam.width) + ", 3]";
    if (t == nullptr)
      return Status(StatusCode::kNotFound, "reference has no tensor '" + name + "'");
    if (t->dtype != DType::kU8 || t->rank != 4 || t->dims[1] != cam.height ||
        t->dims[2] != cam.width || t->dims[3] != 3)
      return ShapeError(name, *t, want);
    HYDRA_RETURN_IF_ERROR(tick_count(name, *t));
    r->frames_.push_back(t->u8());
  }
  for (const LowDimConfig& d : config.low_dim) {
    const std::string name = "obs." + d.name;
    const TensorView* t = r->blob_->Find(name);
    if (t == nullptr)
      return Status(StatusCode::kNotFound, "reference has no tensor '" + name + "'");
    if (t->dtype != DType::kF32 || t->rank != 2 || t->dims[1] != d.dim)
      return ShapeError(name, *t, "f32 [T, " + std::to_string(d.dim) + "]");
    HYDRA_RETURN_IF_ERROR(tick_count(name, *t));
    r->low_dim_.push_back(t->f32());
  }
  if (r->ticks_ <= 0) return Status(StatusCode::kInvalidArgument, "reference has no ticks");
  HYDRA_RETURN_IF_ERROR(CheckMetadata(meta, *r->blob_, config, r->ticks_));
  *out = std::move(r);
  return Status::Ok();
}

std::unique_ptr<ReferenceInputs> ReferenceInputs::Synthetic(const ModelConfig& config, int ticks,
                                                            uint32_t seed) {
  auto r = std::unique_ptr<ReferenceInputs>(new ReferenceInputs());
  r->config_ = &config;
  r->ticks_ = ticks;
  std::mt19937 rng(seed);
  for (const CameraConfig& cam : config.cameras) {
    std::vector<uint8_t> v(static_cast<size_t>(ticks) * cam.height * cam.width * 3);
    for (auto& b : v) b = static_cast<uint8_t>(rng() & 0xFF);
    r->own_frames_.push_back(std::move(v));
    r->frames_.push_back(r->own_frames_.back().data());
  }
  std::normal_distribution<float> normal(0.f, 0.5f);
  for (const LowDimConfig& d : config.low_dim) {
    std::vector<float> v(static_cast<size_t>(ticks) * d.dim);
    for (auto& x : v) x = normal(rng);
    r->own_low_dim_.push_back(std::move(v));
    r->low_dim_.push_back(r->own_low_dim_.back().data());
  }
  return r;
}

void ReferenceInputs::Fill(int tick, Observation* obs) const {
  for (size_t i = 0; i < config_->cameras.size(); ++i) {
    const CameraConfig& cam = config_->cameras[i];
    ImageView& v = obs->images[i];
    v.data = frames_[i] + static_cast<size_t>(tick) * cam.height * cam.width * 3;
    v.height = cam.height;
    v.width = cam.width;
    v.channels = 3;
    v.row_stride = 0;
  }
  for (size_t i = 0; i < config_->low_dim.size(); ++i) {
    obs->low_dim[i] = low_dim_[i] + static_cast<size_t>(tick) * config_->low_dim[i].dim;
    obs->low_dim_size[i] = config_->low_dim[i].dim;
  }
}

const TensorView* ReferenceInputs::Output(const std::string& name) const {
  return blob_ ? blob_->Find("out." + name) : nullptr;
}

}  // namespace hydra::tools
