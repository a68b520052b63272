// hydra-rt run MODEL --observations OBS.npz --out OUT.npz [--reference-kernels]
//
// Steps the policy over every tick of a recorded episode (obs/<input> arrays:
// uint8 [T, H, W, 3] frames at native size, float [T, dim] low-dim) and writes
// per-tick outputs: action [T, A], mode_logits [T, 2] and waypoint [T, 7|8]
// (unnormalized) when the policy has those heads, gmm_means [T, K, A] and
// gmm_logits [T, K] for GMM heads. The LSTM state resets every reset_every
// ticks, as in training.
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "hydra/policy.h"
#include "tools/commands.h"
#include "tools/npz.h"

namespace hydra::tools {
namespace {

struct Inputs {
  int ticks = -1;
  std::vector<const uint8_t*> frames;       // per camera: [T, H, W, 3]
  std::vector<std::vector<float>> low_dim;  // per input: [T, dim]
};

// Checks every input the policy needs; returns all problems, one per line.
std::string GatherInputs(const ModelConfig& c, const std::map<std::string, NpyArray>& npz,
                         Inputs* in) {
  std::string problems;
  auto ticks = [&](const std::string& key, int64_t t) {
    if (in->ticks < 0) in->ticks = static_cast<int>(t);
    if (t != in->ticks)
      problems += "  obs/" + key + " has " + std::to_string(t) + " ticks, other arrays have " +
                  std::to_string(in->ticks) + "\n";
  };
  for (const CameraConfig& cam : c.cameras) {
    const std::string want =
        "u1 [T, " + std::to_string(cam.height) + ", " + std::to_string(cam.width) + ", 3]";
    auto it = npz.find("obs/" + cam.name);
    if (it == npz.end()) {
      problems += "  missing obs/" + cam.name + " (" + want + ")\n";
      continue;
    }
    const NpyArray& a = it->second;
    if (a.dtype != "u1" || a.shape.size() != 4 || a.shape[1] != cam.height ||
        a.shape[2] != cam.width || a.shape[3] != 3) {
      problems += "  obs/" + cam.name + " is " + a.Describe() + ", expected " + want + "\n";
      continue;
    }
    ticks(cam.name, a.shape[0]);
    in->frames.push_back(a.data.data());
  }
  for (const LowDimConfig& d : c.low_dim) {
    const std::string want = "f4 or f8 [T, " + std::to_string(d.dim) + "]";
    auto it = npz.find("obs/" + d.name);
    if (it == npz.end()) {
      problems += "  missing obs/" + d.name + " (" + want + ")\n";
      continue;
    }
    const NpyArray& a = it->second;
    if (a.dtype == "u1" || a.shape.size() != 2 || a.shape[1] != d.dim) {
      problems += "  obs/" + d.name + " is " + a.Describe() + ", expected " + want + "\n";
      continue;
    }
    ticks(d.name, a.shape[0]);
    std::vector<float> v(static_cast<size_t>(a.numel()));
    for (size_t i = 0; i < v.size(); ++i) {
      if (a.dtype == "f4") {
        std::memcpy(&v[i], &a.data[4 * i], 4);
      } else {
        double x;
        std::memcpy(&x, &a.data[8 * i], 8);
        v[i] = static_cast<float>(x);
      }
    }
    in->low_dim.push_back(std::move(v));
  }
  if (problems.empty() && in->ticks <= 0) problems = "  no ticks\n";
  return problems;
}

}  // namespace

int RunCommand(int argc, char** argv) {
  std::string model, observations, out_path;
  PolicyOptions options;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--observations") && i + 1 < argc) {
      observations = argv[++i];
    } else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) {
      out_path = argv[++i];
    } else if (!std::strcmp(argv[i], "--reference-kernels")) {
      options.reference_kernels = true;
    } else if (argv[i][0] != '-' && model.empty()) {
      model = argv[i];
    } else {
      std::fprintf(stderr, "run: unexpected argument %s\n", argv[i]);
      return 2;
    }
  }
  if (model.empty() || observations.empty() || out_path.empty()) {
    std::fprintf(stderr,
                 "usage: hydra-rt run MODEL --observations OBS.npz --out OUT.npz "
                 "[--reference-kernels]\n");
    return 2;
  }
  std::unique_ptr<Policy> policy;
  Status s = Policy::Load(model, options, &policy);
  if (!s.ok()) {
    std::fprintf(stderr, "run: %s\n", s.message().c_str());
    return 2;
  }
  std::map<std::string, NpyArray> npz;
  s = ReadNpz(observations, &npz);
  if (!s.ok()) {
    std::fprintf(stderr, "run: %s\n", s.message().c_str());
    return 2;
  }
  const ModelConfig& c = policy->config();
  Inputs in;
  const std::string problems = GatherInputs(c, npz, &in);
  if (!problems.empty()) {
    std::fprintf(stderr, "run: %s does not fit %s:\n%s", observations.c_str(), model.c_str(),
                 problems.c_str());
    return 2;
  }
  const size_t T = static_cast<size_t>(in.ticks);
  const size_t A = static_cast<size_t>(c.action_dim), K = static_cast<size_t>(c.gmm_modes);
  const size_t W = static_cast<size_t>(c.waypoint_dim());
  std::vector<float> action, mode_logits, waypoint, gmm_means, gmm_logits;
  Observation obs;
  PolicyOutput out;
  for (size_t t = 0; t < T; ++t) {
    for (size_t i = 0; i < c.cameras.size(); ++i) {
      const CameraConfig& cam = c.cameras[i];
      obs.images[i] =
          ImageView{in.frames[i] + t * cam.height * cam.width * 3, cam.height, cam.width, 3, 0};
    }
    for (size_t i = 0; i < c.low_dim.size(); ++i) {
      obs.low_dim[i] = in.low_dim[i].data() + t * c.low_dim[i].dim;
      obs.low_dim_size[i] = c.low_dim[i].dim;
    }
    s = policy->Step(obs, &out);
    if (!s.ok()) {
      std::fprintf(stderr, "run: tick %zu: %s\n", t, s.message().c_str());
      return 2;
    }
    action.insert(action.end(), out.action.begin(), out.action.begin() + A);
    if (c.has_mode_head)
      mode_logits.insert(mode_logits.end(), out.mode_logits.begin(), out.mode_logits.end());
    if (c.has_sparse_head) {
      waypoint.insert(waypoint.end(), out.waypoint_position.begin(), out.waypoint_position.end());
      waypoint.insert(waypoint.end(), out.waypoint_quat_xyzw.begin(), out.waypoint_quat_xyzw.end());
      if (W == 8) waypoint.push_back(out.waypoint_gripper);
    }
    if (c.gmm) {
      gmm_means.insert(gmm_means.end(), policy->gmm_means(), policy->gmm_means() + K * A);
      gmm_logits.insert(gmm_logits.end(), policy->gmm_logits(), policy->gmm_logits() + K);
    }
  }
  const int64_t t64 = in.ticks;
  std::vector<NpzEntry> entries = {{"action", {t64, c.action_dim}, &action}};
  if (c.has_mode_head) entries.push_back({"mode_logits", {t64, 2}, &mode_logits});
  if (c.has_sparse_head) entries.push_back({"waypoint", {t64, c.waypoint_dim()}, &waypoint});
  if (c.gmm) {
    entries.push_back({"gmm_means", {t64, c.gmm_modes, c.action_dim}, &gmm_means});
    entries.push_back({"gmm_logits", {t64, c.gmm_modes}, &gmm_logits});
  }
  s = WriteNpz(out_path, entries);
  if (!s.ok()) {
    std::fprintf(stderr, "run: %s\n", s.message().c_str());
    return 2;
  }
  std::string names;
  for (const NpzEntry& e : entries) names += (names.empty() ? "" : ", ") + e.key;
  std::printf("wrote %s: %d ticks (%s), hidden state reset every %d ticks\n", out_path.c_str(),
              in.ticks, names.c_str(), c.reset_every);
  return 0;
}

}  // namespace hydra::tools
