// The LSTM cell update and the activations, shared by both kernel families.
#pragma once

namespace hydra::ref {

// One LSTM cell on gates = W [x; h] + b (PyTorch gate order i, f, g, o);
// h and c are updated in place. `gates` is scratch of 4 * hidden floats.
void LstmCell(int hidden, const float* gates, float* h, float* c);
void Relu(int n, float* x);
void Tanh(int n, float* x);

}  // namespace hydra::ref
