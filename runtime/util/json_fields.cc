#include "util/json_fields.h"

#include <locale>
#include <sstream>

namespace hydra::json {
namespace {

// A limit as a reader writes it ("0", "0.5", "1e+30"), in any locale.
std::string Limit(double v) {
  std::ostringstream os;
  os.imbue(std::locale::classic());
  os << v;
  return os.str();
}

}  // namespace

Status FieldError(const std::string& field, const std::string& what, const std::string& document) {
  return Status(StatusCode::kInvalidArgument, document + " field '" + field + "' " + what);
}

Status Fields::Int(const std::string& key, int lo, int hi, int* out) {
  const Value* v = Get(key);
  if (v == nullptr) return Error(key, "is missing");
  if (!IsIntegerIn(*v, lo, hi))
    return Error(key,
                 "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  *out = static_cast<int>(v->as_number());
  return Status::Ok();
}

Status Fields::Float(const std::string& key, double lo, double hi, float* out) {
  const Value* v = Get(key);
  if (v == nullptr) return Error(key, "is missing");
  if (!v->is_number() || !(v->as_number() > lo) || v->as_number() > hi)
    return Error(key, "must be a number in (" + Limit(lo) + ", " + Limit(hi) + "]");
  *out = static_cast<float>(v->as_number());
  return Status::Ok();
}

Status Fields::Number(const std::string& key, double lo, double hi, double* out) {
  const Value* v = Get(key);
  if (v == nullptr) return Error(key, "is missing");
  if (!v->is_number() || !(v->as_number() >= lo) || v->as_number() > hi)
    return Error(key, "must be a number in [" + Limit(lo) + ", " + Limit(hi) + "]");
  *out = v->as_number();
  return Status::Ok();
}

Status Fields::Bool(const std::string& key, bool* out) {
  const Value* v = Get(key);
  if (v == nullptr) return Error(key, "is missing");
  if (!v->is_bool()) return Error(key, "must be true or false");
  *out = v->as_bool();
  return Status::Ok();
}

Status Fields::String(const std::string& key, std::string* out, size_t max_length) {
  const Value* v = Get(key);
  if (v == nullptr) return Error(key, "is missing");
  if (!v->is_string() || v->as_string().empty() || v->as_string().size() > max_length)
    return Error(key, "must be a string of 1.." + std::to_string(max_length) + " characters");
  *out = v->as_string();
  return Status::Ok();
}

Status Fields::Widths(const std::string& key, bool nullable, std::vector<int>* out, bool* present) {
  const Value* v = Get(key);
  if (v == nullptr) return Error(key, "is missing");
  if (present != nullptr) *present = !v->is_null();
  if (v->is_null() && nullable) return Status::Ok();
  if (!v->is_array() || v->items().size() > 8)
    return Error(key, nullable ? "must be null or a list of at most 8 widths"
                               : "must be a list of at most 8 widths");
  out->clear();
  for (const auto& w : v->items()) {
    if (!IsIntegerIn(w, 1, 16384)) return Error(key, "widths must be integers in [1, 16384]");
    out->push_back(static_cast<int>(w.as_number()));
  }
  return Status::Ok();
}

Status Fields::NoUnknown() const {
  for (const auto& m : obj_.members())
    if (!used_.count(m.first)) return Error(m.first, "is not a known field");
  return Status::Ok();
}

}  // namespace hydra::json
