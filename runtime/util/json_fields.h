// Strict reading of JSON objects with one-line errors that name the field:
// "config field 'lstm_hidden' must be an integer in [1, 16384]". Used by the
// model config and the accuracy table.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "hydra/status.h"
#include "util/json.h"

namespace hydra::json {

// "<document> field '<field>' <what>", code kInvalidArgument.
Status FieldError(const std::string& field, const std::string& what,
                  const std::string& document = "config");

// Reads the members of one JSON object, each at most once, and reports unknown ones.
class Fields {
 public:
  Fields(const Value& obj, std::string prefix, std::string document = "config")
      : obj_(obj), prefix_(std::move(prefix)), document_(std::move(document)) {}

  const Value* Get(const std::string& key) {
    used_.insert(key);
    return obj_.Find(key);
  }
  std::string Name(const std::string& key) const { return prefix_ + key; }
  Status Error(const std::string& key, const std::string& what) const {
    return FieldError(Name(key), what, document_);
  }

  Status Int(const std::string& key, int lo, int hi, int* out);
  // A number in (lo, hi].
  Status Float(const std::string& key, double lo, double hi, float* out);
  // A number in [lo, hi].
  Status Number(const std::string& key, double lo, double hi, double* out);
  Status Bool(const std::string& key, bool* out);
  Status String(const std::string& key, std::string* out, size_t max_length = 48);
  // A list of widths, or null when `nullable` (sets *present = false).
  Status Widths(const std::string& key, bool nullable, std::vector<int>* out, bool* present);
  Status NoUnknown() const;

 private:
  const Value& obj_;
  std::string prefix_;
  std::string document_;
  std::set<std::string> used_;
};

}  // namespace hydra::json
