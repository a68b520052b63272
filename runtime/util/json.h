// A small strict JSON reader (RFC 8259) for model configs and scene files.
// Parsing is bounded (nesting depth, input length) and reports the byte offset
// of the first error. Objects keep key order and reject duplicate keys.
// Numbers are read in the "C" locale, whatever LC_NUMERIC the process set.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hydra/status.h"

namespace hydra::json {

enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

class Value {
 public:
  Type type() const { return type_; }
  bool is_null() const { return type_ == Type::kNull; }
  bool is_bool() const { return type_ == Type::kBool; }
  bool is_number() const { return type_ == Type::kNumber; }
  bool is_string() const { return type_ == Type::kString; }
  bool is_array() const { return type_ == Type::kArray; }
  bool is_object() const { return type_ == Type::kObject; }

  bool as_bool() const { return bool_; }
  double as_number() const { return number_; }
  const std::string& as_string() const { return string_; }
  const std::vector<Value>& items() const { return items_; }
  const std::vector<std::pair<std::string, Value>>& members() const { return members_; }

  // Member lookup; nullptr when absent or when this is not an object.
  const Value* Find(std::string_view key) const;

 private:
  friend class Parser;
  Type type_ = Type::kNull;
  bool bool_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<Value> items_;
  std::vector<std::pair<std::string, Value>> members_;
};

// Parses one JSON document (surrounding whitespace allowed, nothing else).
Status Parse(std::string_view text, Value* out);

// Whether `v` is a number with an integral value in [lo, hi].
bool IsIntegerIn(const Value& v, double lo, double hi);

// Name of a type, e.g. "object".
const char* TypeName(Type type);

}  // namespace hydra::json
