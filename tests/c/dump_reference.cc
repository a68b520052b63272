// Writes a fixture's parity reference (STEM.href: per-tick inputs and the
// PyTorch outputs) as STEM.cref, a flat file the C test reads with fread:
//
//   "HYC1", int32 ticks, int32 inputs, int32 bytes per tick of each input
//   (the policy's inputs() order), int32 outputs = 5, int32 floats per tick
//   of action, mode_logits, waypoint, gmm_means, gmm_logits (0: absent);
//   then per tick the inputs' bytes followed by the outputs' floats.
//
// usage: dump_reference STEM...
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "hydra/policy.h"
#include "app/reference_inputs.h"

namespace {

constexpr const char* kOutputs[] = {"action", "mode_logits", "waypoint", "gmm_means", "gmm_logits"};

void Put(std::FILE* f, int32_t v) { std::fwrite(&v, sizeof(v), 1, f); }

int Dump(const std::string& stem) {
  std::unique_ptr<hydra::Policy> policy;
  hydra::Status s = hydra::Policy::Load(stem + ".hblob", {}, &policy);
  std::unique_ptr<hydra::tools::ReferenceInputs> ref;
  if (s.ok()) s = hydra::tools::ReferenceInputs::Open(stem + ".href", policy->config(), &ref);
  if (!s.ok()) {
    std::fprintf(stderr, "dump_reference: %s\n", s.message().c_str());
    return 1;
  }
  const hydra::ModelConfig& c = policy->config();
  std::vector<const hydra::TensorView*> outputs;
  for (const char* name : kOutputs) outputs.push_back(ref->Output(name));
  std::FILE* f = std::fopen((stem + ".cref").c_str(), "wb");
  if (f == nullptr) {
    std::perror((stem + ".cref").c_str());
    return 1;
  }
  std::fwrite("HYC1", 1, 4, f);
  Put(f, ref->ticks());
  Put(f, static_cast<int32_t>(c.cameras.size() + c.low_dim.size()));
  for (const hydra::CameraConfig& cam : c.cameras) Put(f, cam.height * cam.width * 3);
  for (const hydra::LowDimConfig& d : c.low_dim) Put(f, d.dim * 4);
  Put(f, static_cast<int32_t>(outputs.size()));
  for (const hydra::TensorView* t : outputs)
    Put(f, t == nullptr ? 0 : static_cast<int32_t>(t->numel() / ref->ticks()));
  for (int tick = 0; tick < ref->ticks(); ++tick) {
    hydra::Observation obs;
    ref->Fill(tick, &obs);
    for (size_t i = 0; i < c.cameras.size(); ++i)
      std::fwrite(obs.images[i].data, 1,
                  static_cast<size_t>(c.cameras[i].height) * c.cameras[i].width * 3, f);
    for (size_t i = 0; i < c.low_dim.size(); ++i)
      std::fwrite(obs.low_dim[i], 4, static_cast<size_t>(c.low_dim[i].dim), f);
    for (const hydra::TensorView* t : outputs) {
      if (t == nullptr) continue;
      const size_t width = static_cast<size_t>(t->numel() / ref->ticks());
      std::fwrite(t->f32() + tick * width, 4, width, f);
    }
  }
  const bool write_failed = std::ferror(f) != 0;
  return std::fclose(f) == 0 && !write_failed ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  int rc = argc > 1 ? 0 : 2;
  for (int i = 1; i < argc; ++i) rc |= Dump(argv[i]);
  return rc;
}
