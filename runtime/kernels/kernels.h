// Kernel signatures. Every op has a reference version (hydra::ref, plain
// loops, one op per file under reference/) and, where speed matters, a fast
// version (hydra::fast) that tests hold to the reference on odd shapes.
// Tensors are dense float32: feature maps CHW, weights row-major.
#pragma once

#include <cstddef>

namespace hydra {

struct ConvShape {
  int in_channels, in_height, in_width;
  int out_channels, kernel, stride, pad;
  int out_height() const { return (in_height + 2 * pad - kernel) / stride + 1; }
  int out_width() const { return (in_width + 2 * pad - kernel) / stride + 1; }
  int patch() const { return in_channels * kernel * kernel; }  // GEMM depth
};

// out = act(conv(in, weight) + bias [+ residual]); weight [Cout, Cin, k, k].
struct ConvEpilogue {
  const float* bias = nullptr;      // [Cout]
  const float* residual = nullptr;  // [Cout, OH, OW] or nullptr
  bool relu = false;
};

namespace ref {

void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* out);
void MaxPool2d(int channels, int height, int width, int kernel, int stride, int pad,
               const float* in, float* out);
// 1x1 conv to K maps, softmax(. / temperature) over H*W, expected (x, y)
// on linspace(-1, 1) grids; out[2k] = x_k, out[2k + 1] = y_k.
void SpatialSoftmax(int channels, int height, int width, int keypoints, float temperature,
                    const float* in, const float* weight, const float* bias, float* out);
// y[n] = sum_k w[n, k] x[k] + b[n]; b may be nullptr.
void Linear(int n, int k, const float* w, const float* b, const float* x, float* y);
// One LSTM cell on gates = W [x; h] + b (PyTorch gate order i, f, g, o);
// h and c are updated in place. `gates` is scratch of 4 * hidden floats.
void LstmCell(int hidden, const float* gates, float* h, float* c);
void Relu(int n, float* x);
void Tanh(int n, float* x);

}  // namespace ref

namespace fast {

// Rows of B in Gemm are read in whole 16-float vectors: ldb >= GemmLdb(n).
int GemmLdb(int n);
// C[M, N] = A[M, K] B[K, N] + bias[m] [+ R[M, N]], optional ReLU; row-major,
// A and C (and R) have leading dimension K and N, B has ldb.
void Gemm(int m, int n, int k, const float* a, const float* b, int ldb, const ConvEpilogue& e,
          float* c);
// Conv as im2col (into `scratch`, ConvScratchFloats(s) floats, rows padded
// to GemmLdb) + Gemm.
size_t ConvScratchFloats(const ConvShape& s);
void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* scratch, float* out);
void Linear(int n, int k, const float* w, const float* b, const float* x, float* y);

}  // namespace fast

}  // namespace hydra
