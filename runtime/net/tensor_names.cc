#include "net/tensor_names.h"

#include <algorithm>

namespace hydra {

std::string TensorName(std::string_view pattern, std::initializer_list<NameField> fields) {
  std::string out;
  size_t pos = 0;
  while (pos < pattern.size()) {
    const size_t open = pattern.find('{', pos);
    const size_t close = open == std::string_view::npos ? open : pattern.find('}', open);
    if (close == std::string_view::npos) break;
    out += pattern.substr(pos, open - pos);
    const std::string_view field = pattern.substr(open + 1, close - open - 1);
    const auto it = std::find_if(fields.begin(), fields.end(),
                                 [&](const NameField& f) { return f.field == field; });
    out +=
        it != fields.end() ? std::string_view(it->value) : pattern.substr(open, close - open + 1);
    pos = close + 1;
  }
  out += pattern.substr(std::min(pos, pattern.size()));
  return out;
}

}  // namespace hydra
