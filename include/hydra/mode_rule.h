// ModeRule: turns a policy's mode logits into the mode used this tick.
//
//   kArgmax     PolicyOutput::Mode(): sparse unless logit[dense] > logit[sparse].
//   kHysteresis p = softmax(logits)[sparse]. After a dense decision the rule
//               goes sparse when p >= enter_sparse; after a sparse decision it
//               stays sparse while p >= exit_sparse (exit_sparse <= enter_sparse),
//               so p wandering between the two thresholds does not flip the
//               mode (paper, Appendix "Mode Smoothing": mode oscillation).
// A policy without a mode head (has_mode == false) is always dense. The rule
// starts as if the last decision was dense.
#pragma once

#include "hydra/export.h"
#include "hydra/policy_output.h"
#include "hydra/status.h"

namespace hydra {

struct ModeRuleConfig {
  enum class Kind { kArgmax, kHysteresis };
  Kind kind = Kind::kArgmax;
  double enter_sparse = 0.6;
  double exit_sparse = 0.4;
};

class HYDRA_API ModeRule {
 public:
  ModeRule() = default;  // argmax

  // kInvalidArgument unless 0 <= exit_sparse <= enter_sparse <= 1 (hysteresis).
  static Status Create(const ModeRuleConfig& config, ModeRule* out);

  // kModeSparse or kModeDense. Logits must be finite (ModeMachine checks).
  int Decide(const PolicyOutput& policy);

  void Reset() { last_ = kModeDense; }

 private:
  ModeRuleConfig config_;
  int last_ = kModeDense;
};

}  // namespace hydra
