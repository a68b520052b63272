#include "hydra/mode_rule.h"

#include <cmath>
#include <string>

namespace hydra {

Status ModeRule::Create(const ModeRuleConfig& config, ModeRule* out) {
  if (config.kind == ModeRuleConfig::Kind::kHysteresis &&
      !(0.0 <= config.exit_sparse && config.exit_sparse <= config.enter_sparse &&
        config.enter_sparse <= 1.0)) {
    return Status(StatusCode::kInvalidArgument,
                  "mode rule: need 0 <= exit_sparse <= enter_sparse <= 1, got exit " +
                      std::to_string(config.exit_sparse) + ", enter " +
                      std::to_string(config.enter_sparse));
  }
  out->config_ = config;
  out->last_ = kModeDense;
  return Status::Ok();
}

int ModeRule::Decide(const PolicyOutput& policy) {
  if (!policy.has_mode) {
    last_ = kModeDense;
  } else if (config_.kind == ModeRuleConfig::Kind::kArgmax) {
    last_ = policy.Mode();
  } else {
    // softmax(logits)[sparse] = 1 / (1 + exp(dense - sparse)).
    const double diff = static_cast<double>(policy.mode_logits[kModeDense]) -
                        static_cast<double>(policy.mode_logits[kModeSparse]);
    const double p_sparse = 1.0 / (1.0 + std::exp(diff));
    const double threshold = last_ == kModeSparse ? config_.exit_sparse : config_.enter_sparse;
    last_ = p_sparse >= threshold ? kModeSparse : kModeDense;
  }
  return last_;
}

}  // namespace hydra
