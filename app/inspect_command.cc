// hydra-rt inspect MODEL
//
// What a blob holds: its config in brief, the inputs a step needs (names,
// shapes) and the outputs it gives, every tensor with its dtype, shape and
// bytes, the bytes per dtype, the checksum, the arena a loaded policy plans,
// the normalization statistics of its inputs and outputs, its provenance and
// accuracy table when it has them.
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "app/blob_metadata.h"
#include "app/cli.h"
#include "app/commands.h"
#include "hydra/blob.h"
#include "hydra/model_config.h"
#include "hydra/policy.h"

namespace hydra::tools {
namespace {

std::string Widths(const std::vector<int>& w) {
  std::string s = "[";
  for (size_t i = 0; i < w.size(); ++i) s += (i ? ", " : "") + std::to_string(w[i]);
  return s + "]";
}

std::string Values(const float* v, int n) {
  std::string s = "[";
  char text[32];
  for (int i = 0; i < n; ++i) {
    std::snprintf(text, sizeof text, "%s%.6g", i ? ", " : "", v[i]);
    s += text;
  }
  return s + "]";
}

std::string MapLine(const std::string& what, const float* offset, const float* scale, int n,
                    const std::string& note = "") {
  return "  " + what + ": offset " + Values(offset, n) + ", scale " + Values(scale, n) + note +
         "\n";
}

// The normalization statistics (model_config.h AffineMap), the waypoint's
// from the tensors waypoint.mean / waypoint.std in blobs that carry it there.
std::string NormalizationSummary(const ModelConfig& c, const Blob& blob) {
  std::string s;
  for (const LowDimConfig& d : c.low_dim)
    if (!d.normalization.empty())
      s += MapLine("input " + d.name, d.normalization.offset.data(), d.normalization.scale.data(),
                   d.dim);
  const AffineMap& a = c.action_normalization;
  if (!a.empty())
    s += MapLine("output action", a.offset.data(), a.scale.data(), c.action_dim,
                 c.gmm ? " (and every GMM mean)" : "");
  const AffineMap& w = c.waypoint_normalization;
  const TensorView* mean = blob.Find("waypoint.mean");
  const TensorView* std = blob.Find("waypoint.std");
  if (!w.empty())
    s += MapLine("output waypoint", w.offset.data(), w.scale.data(), c.waypoint_dim());
  else if (mean != nullptr && std != nullptr && mean->dtype == DType::kF32 &&
           std->dtype == DType::kF32 && mean->numel() == c.waypoint_dim() &&
           std->numel() == c.waypoint_dim())
    s += MapLine("output waypoint", mean->f32(), std->f32(), c.waypoint_dim(),
                 " (tensors waypoint.mean, waypoint.std)");
  if (s.empty()) return "normalization: none (inputs and outputs in robot units as they are)\n";
  return "normalization (normalized = (raw - offset) / scale, raw = scale * normalized + "
         "offset):\n" +
         s;
}

std::string ConfigSummary(const ModelConfig& c) {
  std::string s = std::to_string(c.cameras.size()) + " camera(s)";
  for (const CameraConfig& cam : c.cameras)
    s += "\n  camera " + cam.name + ": " + std::to_string(cam.height) + "x" +
         std::to_string(cam.width) +
         (cam.resize_height > 0
              ? std::string(", resized (") + (cam.resize_area ? "area" : "linear") + ") to " +
                    std::to_string(cam.resize_height) + "x" + std::to_string(cam.resize_width)
              : std::string()) +
         ", crop " + std::to_string(cam.crop_height) + "x" + std::to_string(cam.crop_width) +
         (cam.swap_channels ? ", channels swapped" : "");
  char line[256];
  std::snprintf(
      line, sizeof line, "\n  trunk: %s ResNet-18, image scale %g, %d keypoints%s\n  low-dim:",
      c.shared_trunk ? "one shared" : "one per camera", c.image_scale, c.num_keypoints,
      c.keypoint_feature_dim > 0 ? (" -> Linear " + std::to_string(c.keypoint_feature_dim)).c_str()
                                 : "");
  s += line;
  for (const LowDimConfig& d : c.low_dim) s += " " + d.name + "(" + std::to_string(d.dim) + ")";
  s += "\n  LSTM " + std::to_string(c.lstm_layers) + "x" + std::to_string(c.lstm_hidden) +
       (c.post_lstm_dim > 0 ? " -> Linear " + std::to_string(c.post_lstm_dim) : "") +
       ", reset every " + std::to_string(c.reset_every) + " ticks";
  s += "\n  action head: " +
       (c.gmm ? "GMM, " + std::to_string(c.gmm_modes) + " modes" : std::string("deterministic")) +
       ", hidden " + Widths(c.action_hidden) + ", " + std::to_string(c.action_dim) + " dims";
  s += "\n  mode head: " + (c.has_mode_head ? "hidden " + Widths(c.mode_hidden) : "none");
  s += "\n  SparseNet: " + (c.has_sparse_head ? "hidden " + Widths(c.sparse_hidden) : "none");
  return s + "\n";
}

int Inspect(const std::string& model) {
  std::unique_ptr<Blob> blob;
  Status s = Blob::Open(model, &blob);
  ModelConfig config;
  if (s.ok()) s = ModelConfig::FromJson(blob->config_json(), &config);
  BlobMetadata meta;
  if (s.ok()) s = ReadBlobMetadata(*blob, &meta);
  if (!s.ok()) {
    std::fprintf(stderr, "inspect: %s: %s\n", model.c_str(), s.message().c_str());
    return 2;
  }
  std::printf("%s: hydra-rt blob version %u, %zu bytes, CRC-32 %08x\nconfig: %s", model.c_str(),
              blob->version(), blob->size(), blob->checksum(), ConfigSummary(config).c_str());
  std::printf("inputs:\n");
  for (const CameraConfig& cam : config.cameras)
    std::printf("  %-24s uint8 [%d, %d, 3]  camera frame, native size\n", cam.name.c_str(),
                cam.height, cam.width);
  for (const LowDimConfig& d : config.low_dim)
    std::printf("  %-24s float [%d]\n", d.name.c_str(), d.dim);
  std::printf("outputs:\n  %-24s float [%d]\n", "action", config.action_dim);
  if (config.gmm)
    std::printf("  %-24s float [%d, %d]\n  %-24s float [%d]\n", "gmm_means", config.gmm_modes,
                config.action_dim, "gmm_logits", config.gmm_modes);
  if (config.has_mode_head) std::printf("  %-24s float [2]  (sparse, dense)\n", "mode_logits");
  if (config.has_sparse_head)
    std::printf("  %-24s float [%d]  (position, quaternion xyzw%s)\n", "waypoint",
                config.waypoint_dim(), config.waypoint_gripper ? ", gripper" : "");
  std::printf("%s", NormalizationSummary(config, *blob).c_str());
  std::printf("tensors (%zu):\n  %-48s %-5s %-22s %12s\n", blob->tensors().size(), "name", "dtype",
              "shape", "bytes");
  std::map<std::string, std::pair<int, size_t>> per_dtype;
  for (const TensorView& t : blob->tensors()) {
    const size_t bytes = t.bytes + 4 * t.scale_count;
    std::printf("  %-48s %-5s %-22s %12zu\n", t.name.c_str(), DTypeName(t.dtype),
                t.ShapeString().c_str(), bytes);
    auto& d = per_dtype[DTypeName(t.dtype)];
    ++d.first;
    d.second += bytes;
  }
  std::printf("bytes per dtype:");
  for (const auto& [dtype, d] : per_dtype)
    std::printf(" %s %zu (%d tensors);", dtype.c_str(), d.second, d.first);
  std::printf("\n%s",
              meta.has_provenance ? meta.provenance.Format().c_str() : "no provenance recorded\n");
  std::printf("%s", meta.has_accuracy
                        ? meta.accuracy.Format().c_str()
                        : "no accuracy table (export with --dtype auto to measure one)\n");
  std::unique_ptr<Policy> policy;
  s = Policy::Load(model, {}, &policy);
  if (!s.ok()) {
    std::fprintf(stderr, "inspect: the policy does not load: %s\n", s.message().c_str());
    return 2;
  }
  std::printf(
      "policy: weights %zu bytes, arena %zu bytes (one buffer for every activation), "
      "loaded in %.1f ms\n",
      policy->weight_bytes(), policy->arena_bytes(), policy->load_ms());
  std::printf("kernels at CPU level %s (HYDRA_CPU caps it):\n", policy->cpu_level());
  const std::vector<Policy::OpKernel>& kernels = policy->kernels();
  for (size_t i = 0; i < kernels.size(); ++i)
    std::printf("  %3zu  %-32s %s\n", i, kernels[i].stage.c_str(), kernels[i].kernel.c_str());
  return 0;
}

}  // namespace

void AddInspectCommand(CLI::App* app, int* exit_code) {
  auto model = std::make_shared<std::string>();
  CLI::App* cmd = app->add_subcommand(
      "inspect",
      "config, inputs and outputs, tensors (dtype, shape, bytes), checksum, arena bytes, the "
      "accuracy table, load time and the kernel each op runs");
  cmd->add_option("MODEL", *model, "policy blob (.hblob)")->required();
  cmd->footer("Exit codes: 0 success, 2 bad input or usage (a blob that does not load).");
  cmd->callback([model, exit_code] { *exit_code = Inspect(*model); });
}

}  // namespace hydra::tools
