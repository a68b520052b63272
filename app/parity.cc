#include "app/parity.h"

#include <cmath>
#include <cstdio>

#include "util/status_macros.h"

namespace hydra::tools {
namespace {

int ArgMax(const float* x, int n) {
  int best = 0;
  for (int i = 1; i < n; ++i)
    if (x[i] > x[best]) best = i;
  return best;
}

// Reference logits' best minus second best.
float TopGap(const float* x, int n) {
  const int best = ArgMax(x, n);
  float second = -INFINITY;
  for (int i = 0; i < n; ++i)
    if (i != best) second = std::fmax(second, x[i]);
  return x[best] - second;
}

void Compare(const float* got, const float* want, int n, int tick, OutputError* e) {
  for (int i = 0; i < n; ++i) {
    const double d = std::fabs(static_cast<double>(got[i]) - want[i]);
    if (d > e->max_abs || std::isnan(d)) {
      e->max_abs = std::isnan(d) ? INFINITY : d;
      e->max_rel = d / std::fmax(std::fabs(want[i]), 1e-6);
      e->worst_tick = tick;
    }
  }
}

}  // namespace

bool ParityReport::passed() const {
  for (const auto& o : outputs)
    if (!o.ok()) return false;
  return mode_mismatch_ticks.empty() && gmm_mismatch_ticks.empty() && ticks > 0;
}

Status ReplayReference(Policy* policy, const ReferenceInputs& ref, double tolerance,
                       ParityReport* report) {
  const ModelConfig& c = policy->config();
  const std::vector<OutputArray> expected = policy->OutputArrays();  // names and widths
  std::vector<const float*> want;
  *report = ParityReport();
  report->ticks = ref.ticks();
  for (const OutputArray& e : expected) {
    const int width = static_cast<int>(e.values.size());
    const TensorView* t = ref.Output(e.name);
    if (t == nullptr)
      return Status(StatusCode::kNotFound, "reference has no output '" + e.name + "'");
    if (t->dtype != DType::kF32 || t->dims[0] != ref.ticks() ||
        t->numel() != int64_t{ref.ticks()} * width)
      return Status(StatusCode::kInvalidArgument, "reference output '" + e.name + "' has shape " +
                                                      t->ShapeString() + ", expected [T, " +
                                                      std::to_string(width) + "]");
    want.push_back(t->f32());
    OutputError err;
    err.name = e.name;
    err.tolerance = tolerance;
    report->outputs.push_back(err);
  }
  const float *ref_means = nullptr, *ref_logits = nullptr;
  if (c.gmm) {
    ref_means = want[expected.size() - 2];
    ref_logits = want[expected.size() - 1];
  }
  policy->Reset();
  Observation obs;
  PolicyOutput out;
  for (int t = 0; t < ref.ticks(); ++t) {
    ref.Fill(t, &obs);
    Status s = policy->Step(obs, &out);
    if (!s.ok()) return Status(s.code(), "tick " + std::to_string(t) + ": " + s.message());
    const std::vector<OutputArray> got = policy->OutputArrays(&out);
    for (size_t k = 0; k < expected.size(); ++k) {
      const int w = static_cast<int>(expected[k].values.size());
      const float* row = want[k] + static_cast<size_t>(t) * w;
      const std::string& name = expected[k].name;
      if (name == "action" && c.gmm) {
        const int modes = c.gmm_modes;
        const float* logits = ref_logits + static_cast<size_t>(t) * modes;
        const int ref_choice = ArgMax(logits, modes), choice = ArgMax(policy->gmm_logits(), modes);
        ++report->gmm_ticks;
        if (TopGap(logits, modes) < report->gmm_min_margin) {
          report->gmm_min_margin = TopGap(logits, modes);
          report->gmm_min_margin_tick = t;
        }
        if (choice != ref_choice) {
          if (TopGap(logits, modes) <= tolerance) {
            ++report->gmm_near_ties;
            row = ref_means + (static_cast<size_t>(t) * modes + choice) * c.action_dim;
          } else {
            report->gmm_mismatch_ticks.push_back(t);
          }
        }
      }
      Compare(got[k].values.data(), row, w, t, &report->outputs[k]);
      if (name == "mode_logits") {
        ++report->mode_ticks;
        if (TopGap(row, 2) < report->mode_min_margin) {
          report->mode_min_margin = TopGap(row, 2);
          report->mode_min_margin_tick = t;
        }
        const int ref_mode = row[1] > row[0] ? kModeDense : kModeSparse;
        if (ref_mode != out.Mode()) report->mode_mismatch_ticks.push_back(t);
      }
    }
  }
  return Status::Ok();
}

double DefaultTolerance(const Blob& blob, std::string* precision) {
  bool f16 = false, f16_conv = false, bf16_conv = false, int16_stem = false;
  for (const TensorView& t : blob.tensors()) {
    int16_stem = int16_stem || t.dtype == DType::kI16;  // only the stem may be int16
    if (t.dtype == DType::kI8) {
      *precision = "int8";
      return 5e-2;
    }
    f16 = f16 || t.dtype == DType::kF16;
    f16_conv = f16_conv || (t.dtype == DType::kF16 && t.name.find(".trunk.") != std::string::npos);
    bf16_conv = bf16_conv || t.dtype == DType::kBf16;  // only conv weights may be bf16
  }
  if (bf16_conv) {
    *precision = "bf16-compute convs";
    return 4e-2;
  }
  if (f16_conv) {
    *precision = "f16-compute convs";
    return 2e-2;
  }
  if (f16 || int16_stem) {
    *precision = f16 && int16_stem ? "f16, int16 stem" : f16 ? "f16" : "int16 stem";
    return 1e-3;
  }
  *precision = "f32";
  return 1e-4;
}

std::string FormatParityTable(const ParityReport& r) {
  std::string s;
  char line[256];
  std::snprintf(line, sizeof line, "%-12s %12s %12s %10s %6s  %s\n", "output", "max_abs_err",
                "max_rel_err", "tolerance", "tick", "result");
  s += line;
  for (const auto& o : r.outputs) {
    std::snprintf(line, sizeof line, "%-12s %12.3e %12.3e %10.1e %6d  %s\n", o.name.c_str(),
                  o.max_abs, o.max_rel, o.tolerance, o.worst_tick, o.ok() ? "ok" : "MISMATCH");
    s += line;
  }
  if (r.mode_ticks > 0) {
    std::snprintf(line, sizeof line, "%-12s %d/%d ticks agree%34s\n", "mode",
                  r.mode_ticks - static_cast<int>(r.mode_mismatch_ticks.size()), r.mode_ticks,
                  r.mode_mismatch_ticks.empty() ? "ok" : "MISMATCH");
    s += line;
    std::snprintf(line, sizeof line, "%-12s smallest reference margin %.3g (tick %d)\n", "",
                  r.mode_min_margin, r.mode_min_margin_tick);
    s += line;
  }
  if (r.gmm_ticks > 0) {
    const int ties = r.gmm_near_ties, wrong = static_cast<int>(r.gmm_mismatch_ticks.size());
    char text[96];
    std::snprintf(text, sizeof text, "%d/%d ticks agree, %d near tie%s", r.gmm_ticks - ties - wrong,
                  r.gmm_ticks, ties, ties == 1 ? "" : "s");
    std::snprintf(line, sizeof line, "%-12s %-46s%s\n", "gmm choice", text,
                  wrong == 0 ? "ok" : "MISMATCH");
    s += line;
    std::snprintf(line, sizeof line, "%-12s smallest reference margin %.3g (tick %d)\n", "",
                  r.gmm_min_margin, r.gmm_min_margin_tick);
    s += line;
  }
  std::snprintf(line, sizeof line, "%d ticks: %s\n", r.ticks, r.passed() ? "PASS" : "FAIL");
  s += line;
  return s;
}

}  // namespace hydra::tools
