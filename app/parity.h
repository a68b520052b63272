// Parity: replay a reference file through a Policy and compare every output
// against what PyTorch recorded.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "app/reference_inputs.h"
#include "hydra/policy.h"

namespace hydra::tools {

struct OutputError {
  std::string name;
  double max_abs = 0.0;
  double max_rel = 0.0;  // |d| / max(|ref|, 1e-6) at the worst element
  int worst_tick = 0;
  double tolerance = 0.0;
  bool ok() const { return max_abs <= tolerance; }
};

struct ParityReport {
  int ticks = 0;
  std::vector<OutputError> outputs;
  int mode_ticks = 0;  // ticks with a mode decision to compare
  std::vector<int> mode_mismatch_ticks;
  // The reference's smallest lead of the chosen logit (mode; GMM component).
  double mode_min_margin = INFINITY, gmm_min_margin = INFINITY;
  int mode_min_margin_tick = 0, gmm_min_margin_tick = 0;
  // GMM heads: the component whose mean is the action. Where the reference's
  // two best logits are within the tolerance either is a correct choice (a
  // near tie), and the action is held to the mean of the one chosen.
  int gmm_ticks = 0;
  int gmm_near_ties = 0;
  std::vector<int> gmm_mismatch_ticks;
  bool passed() const;
};

// Resets `policy`, steps it over every tick and fills `report`. Outputs:
// action, waypoint, mode_logits, gmm_means, gmm_logits (those recorded).
Status ReplayReference(Policy* policy, const ReferenceInputs& ref, double tolerance,
                       ParityReport* report);

// check's default tolerance for a blob: its documented bound for the
// loosest weight precision it holds (int8 5e-2; bf16 convs 4e-2, above the
// sensitive fixtures' 2.8e-2 (README); f16 convs, computed in half, 2e-2;
// f16 Linear/LSTM or an int16 stem 1e-3; f32 1e-4);
// *precision names that precision.
double DefaultTolerance(const Blob& blob, std::string* precision);

// The per-output error table printed by `hydra-rt check`.
std::string FormatParityTable(const ParityReport& report);

}  // namespace hydra::tools
