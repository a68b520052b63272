#include <cmath>

#include "kernels/elementwise.h"

namespace hydra::ref {
namespace {

float Sigmoid(float x) { return 1.f / (1.f + std::exp(-x)); }

}  // namespace

void LstmCell(int hidden, const float* gates, float* h, float* c) {
  const float* gi = gates;
  const float* gf = gates + hidden;
  const float* gg = gates + 2 * hidden;
  const float* go = gates + 3 * hidden;
  for (int j = 0; j < hidden; ++j) {
    const float cn = Sigmoid(gf[j]) * c[j] + Sigmoid(gi[j]) * std::tanh(gg[j]);
    c[j] = cn;
    h[j] = Sigmoid(go[j]) * std::tanh(cn);
  }
}

}  // namespace hydra::ref
