// A blob's metadata document (exporter/provenance.py): where its weights came
// from and, once the exporter's gate has measured it, its accuracy table.
// Version 3 blobs hold {"format": "hydra-metadata", "provenance", "accuracy"};
// version 2 blobs hold the accuracy table itself.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "app/accuracy_table.h"
#include "hydra/blob.h"

namespace hydra::tools {

struct Provenance {
  std::string exporter;           // "hydra-rt 0.1.0"
  std::string family;             // hydra, robomimic, muse, preset, config or python
  std::string checkpoint;         // the source file's name (empty: none)
  std::string checkpoint_sha256;  // 64 hex digits (empty: none)
  std::vector<std::pair<std::string, std::string>> precision;  // group -> option
  std::string date;                                            // UTC, ISO 8601

  std::string Format() const;  // one line
};

struct BlobMetadata {
  bool has_provenance = false, has_accuracy = false;
  Provenance provenance;
  AccuracyTable accuracy;
};

// Parses and validates `blob`'s metadata (none: both flags false, Ok); errors
// name the field ("blob metadata field 'provenance.date' ...").
Status ReadBlobMetadata(const Blob& blob, BlobMetadata* out);

}  // namespace hydra::tools
