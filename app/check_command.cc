// hydra-rt check MODEL REFERENCE [--atol X] [--reference-kernels]
//
// Replays the reference through the policy and prints each output's error,
// the decisions' agreement and smallest reference margins, and the blob's
// accuracy table when it has one. The tolerance defaults to the documented
// bound of the blob's loosest weight precision (DefaultTolerance).
#include <cstdio>
#include <memory>
#include <string>

#include "app/blob_metadata.h"
#include "app/cli.h"
#include "app/commands.h"
#include "app/parity.h"
#include "hydra/policy.h"

namespace hydra::tools {

namespace {

struct CheckArgs {
  std::string model, reference;
  double atol = -1;  // unset: from the blob
  PolicyOptions options;
};

int Check(const CheckArgs& args) {
  const std::string& model = args.model;
  const PolicyOptions& options = args.options;
  double atol = args.atol;
  std::unique_ptr<Policy> policy;
  Status s = Policy::Load(model, options, &policy);
  if (!s.ok()) {
    std::fprintf(stderr, "check: %s\n", s.message().c_str());
    return 2;
  }
  std::unique_ptr<Blob> blob;
  s = Blob::Open(model, &blob);
  BlobMetadata meta;
  if (s.ok()) s = ReadBlobMetadata(*blob, &meta);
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
  s = ReferenceInputs::Open(args.reference, policy->config(), &ref);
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
  if (meta.has_accuracy) std::printf("%s", meta.accuracy.Format().c_str());
  return report.passed() ? 0 : 1;
}

}  // namespace

void AddCheckCommand(CLI::App* app, int* exit_code) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* cmd = app->add_subcommand("check", "replay a reference, report parity");
  cmd->add_option("MODEL", args->model, "policy blob (.hblob)")->required();
  cmd->add_option("REFERENCE", args->reference, "reference (.href) exported with the blob")
      ->required();
  cmd->add_option("--atol", args->atol,
                  "max abs error per output (default: the documented bound of the blob's "
                  "loosest weight precision: int8 5e-2, bf16 convs 4e-2, f16 convs (half "
                  "compute) 2e-2, f16 Linear/LSTM or the int16 stem 1e-3, f32 1e-4)")
      ->check(FiniteNumber(0.0));
  cmd->add_flag("--reference-kernels", args->options.reference_kernels,
                "run the plain-loop reference kernels instead of the fast ones");
  cmd->footer(
      "Exit codes: 0 every output within the tolerance and every mode decision agrees, 1 a "
      "mismatch, 2 bad input or usage (a reference that disagrees with its metadata or the "
      "policy is bad input).");
  cmd->callback([args, exit_code] { *exit_code = Check(*args); });
}

}  // namespace hydra::tools
