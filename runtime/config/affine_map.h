// Reading the model config's normalization fields (hydra/model_config.h
// AffineMap): {"offset": [dim numbers], "scale": [dim numbers]}.
#pragma once

#include <string>

#include "hydra/model_config.h"
#include "util/json.h"

namespace hydra {

// `v` (the config field `where`) as a map of `dim` values: every offset
// finite, every scale finite and > 0 as a float; errors name the field and
// the element.
Status ParseAffineMap(const json::Value& v, const std::string& where, int dim, AffineMap* out);

}  // namespace hydra
