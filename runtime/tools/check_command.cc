// hydra-rt check MODEL REFERENCE [--atol X] [--reference-kernels]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "hydra/policy.h"
#include "tools/commands.h"
#include "tools/parity.h"

namespace hydra::tools {

int CheckCommand(int argc, char** argv) {
  std::string model, reference;
  double atol = 1e-4;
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
  std::printf("%s: %s kernels, arena %zu bytes\n%s", model.c_str(),
              options.reference_kernels ? "reference" : "fast", policy->arena_bytes(),
              FormatParityTable(report).c_str());
  return report.passed() ? 0 : 1;
}

}  // namespace hydra::tools
