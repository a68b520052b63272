#include "config/affine_map.h"

#include <cmath>
#include <cstdio>

#include "util/json_fields.h"
#include "util/status_macros.h"

namespace hydra {
namespace {

std::string Describe(const json::Value& x) {
  if (!x.is_number()) return std::string("a ") + json::TypeName(x.type());
  char text[32];
  std::snprintf(text, sizeof text, "%g", x.as_number());
  return text;
}

Status Numbers(json::Fields& f, const std::string& key, int dim, bool positive,
               std::vector<float>* out) {
  const std::string rule =
      "must be a list of " + std::to_string(dim) + " finite numbers" + (positive ? " > 0" : "");
  const json::Value* v = f.Get(key);
  if (v == nullptr) return f.Error(key, "is missing");
  if (!v->is_array() || v->items().size() != static_cast<size_t>(dim)) return f.Error(key, rule);
  out->clear();
  for (size_t i = 0; i < v->items().size(); ++i) {
    const json::Value& x = v->items()[i];
    const float value = x.is_number() ? static_cast<float>(x.as_number()) : NAN;
    if (!std::isfinite(value) || (positive && !(value > 0.f)))
      return f.Error(key, rule + " (element " + std::to_string(i) + " is " + Describe(x) + ")");
    out->push_back(value);
  }
  return Status::Ok();
}

}  // namespace

Status ParseAffineMap(const json::Value& v, const std::string& where, int dim, AffineMap* out) {
  if (!v.is_object()) return json::FieldError(where, "must be an object {offset, scale}");
  json::Fields f(v, where + ".");
  AffineMap m;
  HYDRA_RETURN_IF_ERROR(Numbers(f, "offset", dim, false, &m.offset));
  HYDRA_RETURN_IF_ERROR(Numbers(f, "scale", dim, true, &m.scale));
  HYDRA_RETURN_IF_ERROR(f.NoUnknown());
  *out = std::move(m);
  return Status::Ok();
}

}  // namespace hydra
