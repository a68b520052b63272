// The blob's tensor names (generated from exporter/tensor_names.py, the one
// source both languages read): module name patterns with {field}s, and the
// suffixes a tensor adds, e.g. TensorName(kLstm, {{"layer", 0}}) + kWeightIhSuffix.
#pragma once

#include <initializer_list>
#include <string>
#include <string_view>

#include "net/tensor_names.inc"

namespace hydra {

// One {field} of a pattern and its value (a number or a word).
struct NameField {
  NameField(std::string_view name, int number) : field(name), value(std::to_string(number)) {}
  NameField(std::string_view name, std::string_view word) : field(name), value(word) {}
  std::string_view field;
  std::string value;
};

// `pattern` with each {field} replaced by its value; a field without a value
// is kept as written (a bug the tensor lookup then names).
std::string TensorName(std::string_view pattern, std::initializer_list<NameField> fields = {});

}  // namespace hydra
