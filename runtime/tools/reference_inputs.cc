#include "tools/reference_inputs.h"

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

}  // namespace

Status ReferenceInputs::Open(const std::string& path, const ModelConfig& config,
                             std::unique_ptr<ReferenceInputs>* out) {
  auto r = std::unique_ptr<ReferenceInputs>(new ReferenceInputs());
  r->config_ = &config;
  HYDRA_RETURN_IF_ERROR(Blob::Open(path, &r->blob_));
  json::Value meta;
  HYDRA_RETURN_IF_ERROR(json::Parse(r->blob_->config_json(), &meta));
  const json::Value* format = meta.Find("format");
  if (format == nullptr || !format->is_string() || format->as_string() != "hydra-reference")
    return Status(StatusCode::kInvalidArgument, path + " is not a hydra-reference file");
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
