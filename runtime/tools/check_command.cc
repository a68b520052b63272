// hydra-rt check MODEL REFERENCE [--atol X] [--reference-kernels]
//
// Replays the reference through the policy and prints each output's error,
// the decisions' agreement and smallest reference margins, and the blob's
// accuracy table when it has one. The tolerance defaults to the documented
// bound of the blob's loosest weight precision (DefaultTolerance).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "hydra/policy.h"
#include "tools/accuracy_table.h"
#include "tools/commands.h"
#include "tools/parity.h"

namespace hydra::tools {

int CheckCommand(int argc, char** argv) {
  std::string model, reference;
  double atol = -1;  // unset: from the blob
  PolicyOptions options;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--atol") && i + 1 < argc) {
      char* end = nullptr;
      atol = std::strtod(argv[++i], &end);
      if (*end != '\0' || !(atol >= 0)) {
        std::fprintf(stderr, "check: --atol needs a non-negative number\n");
        return 2;
      }
    } else if (!std::strcmp(argv[i], "--reference-kernels")) {
      options.reference_kernels = true;
    } else if (argv[i][0] == '-') {
      std::fprintf(stderr, "check: unknown option %s\n", argv[i]);
      return 2;
    } else if (model.empty()) {
      model = argv[i];
    } else if (reference.empty()) {
      reference = argv[i];
    } else {
      std::fprintf(stderr, "check: too many arguments\n");
      return 2;
    }
  }
  if (reference.empty()) {
    std::fprintf(stderr,
                 "usage: hydra-rt check MODEL REFERENCE [--atol X] [--reference-kernels]\n");
    return 2;
  }
  std::unique_ptr<Policy> policy;
  Status s = Policy::Load(model, options, &policy);
  if (!s.ok()) {
    std::fprintf(stderr, "check: %s\n", s.message().c_str());
    return 2;
  }
  std::unique_ptr<Blob> blob;
  s = Blob::Open(model, &blob);
  AccuracyTable table;
  bool has_table = false;
  if (s.ok()) s = ReadAccuracyTable(*blob, &table, &has_table);
  if (!s.ok()) {
    std::fprintf(stderr, "check: %s: %s\n", model.c_str(), s.message().c_str());
    return 2;
  }
  std::string tolerance_source = "--atol";
  if (atol < 0) {
    std::string precision;
    atol = DefaultTolerance(*blob, &precision);
    tolerance_source =
        "the documented bound of the blob's loosest precision, " + precision + "; --atol overrides";
  }
  std::unique_ptr<ReferenceInputs> ref;
  s = ReferenceInputs::Open(reference, policy->config(), &ref);
  if (!s.ok()) {
    std::fprintf(stderr, "check: %s\n", s.message().c_str());
    return 2;
  }
  ParityReport report;
  s = ReplayReference(policy.get(), *ref, atol, &report);
  if (!s.ok()) {
    std::fprintf(stderr, "check: %s\n", s.message().c_str());
    return 2;
  }
  std::printf("%s: %s kernels, arena %zu bytes, tolerance %.1e (%s)\n%s", model.c_str(),
              options.reference_kernels ? "reference" : "fast", policy->arena_bytes(), atol,
              tolerance_source.c_str(), FormatParityTable(report).c_str());
  if (has_table) std::printf("%s", table.Format().c_str());
  return report.passed() ? 0 : 1;
}

}  // namespace hydra::tools
