// The accuracy table the exporter's gate (exporter/gate.py) stores in a
// blob's metadata: the precision of each tensor group and what that blob
// measured against the float PyTorch policy on one episode.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hydra/status.h"
#include "util/json.h"
#include "util/json_fields.h"

namespace hydra::tools {

struct AccuracyTable {
  struct Decision {
    std::string name;  // "mode" or "gmm_component"
    int ticks = 0, kept = 0;
    double smallest_reference_margin = 0;
    int smallest_margin_tick = 0;
    double smallest_headroom = 0;  // how many times the errors could grow before a flip
    // The smallest margin over the largest lead error of any tick (-1: not
    // recorded, tables before it), and that error.
    double decoupled_headroom = -1, largest_lead_error = 0;
  };
  // Ticks held out of the gate's search (ticks 0: none): the last of the
  // episode, or whole episodes of their own.
  struct HeldOut {
    int ticks = 0;
    std::vector<std::string> episodes;
    std::vector<std::pair<std::string, double>> max_abs_error;
    std::vector<Decision> decisions;
  };
  std::string episode;
  int ticks = 0;
  double safety = 0;            // the headroom the gate demands
  double decoupled_safety = 0;  // the decoupled headroom it demands (0: not recorded)
  std::vector<std::pair<std::string, std::string>> precision;  // group -> f32 / f16 / int8
  std::vector<std::pair<std::string, double>> max_abs_error, bounds;
  std::vector<Decision> decisions;
  HeldOut held_out;
  double tick_ms = 0, f32_tick_ms = 0;  // median ticks, one after another
  int threads = 1;                      // policy threads of those timings (absent: 1)
  int candidates = 0;

  // Parses and validates; errors name the field ("accuracy table field 'ticks' ...").
  static Status FromJson(std::string_view json, AccuracyTable* out);
  // The same of a parsed object; `prefix` ("accuracy.") starts its field names.
  static Status FromValue(const json::Value& value, const std::string& prefix, AccuracyTable* out);
  std::string Format() const;
};

// The object member "precision" ({group: "f32" | "f16" | "bf16" | "int8"}) of `f`.
Status ReadPrecision(json::Fields& f, const std::string& document,
                     std::vector<std::pair<std::string, std::string>>* out);

}  // namespace hydra::tools
