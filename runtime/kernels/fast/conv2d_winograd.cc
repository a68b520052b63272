// Winograd F(2x2, 3x3) fp32 conv (kernels.h): per chunk of 2x2 output tiles,
// the input transform V = B^T d B of each 4x4 input tile, then for each of
// the 16 transform positions one 1x1 conv (Conv2dRange: tiles as pixels) of
// V by the weights transformed at load, U = G g G^T, then the output
// transform Y = A^T M A with the epilogue. 16 products per tile and channel
// pair instead of 36 direct ones.
#include <algorithm>
#include <cstddef>

#include "kernels/conv2d.h"
#include "kernels/fast/conv_window.h"
#include "kernels/fast/simd.h"
#include "kernels/packing/weight_packing.h"

namespace hydra::fast {
namespace {

constexpr int kPositions = 16;  // the 4 x 4 transform positions xi = 4 i + j

int TileRows(const ConvShape& s) { return (s.out_height() + 1) / 2; }
int TileCols(const ConvShape& s) { return (s.out_width() + 1) / 2; }

// V[xi][q][c] = (B^T d B)[xi] for chunk tiles q = tile - tile0,
// B^T = [1 0 -1 0; 0 1 1 0; 0 -1 1 0; 0 1 0 -1].
template <typename V>
__attribute__((always_inline)) inline void InputTransformBody(const ConvShape& s, const float* in,
                                                              int tile0, int tile1, float* v) {
  constexpr int kL = kLanes<V>;
  const int c = s.in_channels, th = TileRows(s), tw = TileCols(s), n = tile1 - tile0;
  const size_t plane = static_cast<size_t>(n) * c;
  for (int tile = tile0; tile < tile1; ++tile) {
    const int b = tile / (th * tw), y0 = tile / tw % th * 2 - 1, x0 = tile % tw * 2 - 1;
    const float* row[4][4];
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        const int y = y0 + i, x = x0 + j;
        row[i][j] = y >= 0 && y < s.in_height && x >= 0 && x < s.in_width
                        ? in + ((static_cast<size_t>(b) * s.in_height + y) * s.in_width + x) * c
                        : kZeroRow<float>;
      }
    float* out = v + static_cast<size_t>(tile - tile0) * c;
    for (int ch = 0; ch < c; ch += kL) {
      V t[4][4];
      for (int j = 0; j < 4; ++j) {
        const V d0 = LoadVec<V>(row[0][j] + ch), d1 = LoadVec<V>(row[1][j] + ch);
        const V d2 = LoadVec<V>(row[2][j] + ch), d3 = LoadVec<V>(row[3][j] + ch);
        t[0][j] = d0 - d2, t[1][j] = d1 + d2, t[2][j] = d2 - d1, t[3][j] = d1 - d3;
      }
      for (int i = 0; i < 4; ++i) {
        float* o = out + static_cast<size_t>(4 * i) * plane + ch;
        StoreVec(o, t[i][0] - t[i][2]);
        StoreVec(o + plane, t[i][1] + t[i][2]);
        StoreVec(o + 2 * plane, t[i][2] - t[i][1]);
        StoreVec(o + 3 * plane, t[i][1] - t[i][3]);
      }
    }
  }
}

// out = act(A^T M A + bias [+ residual]) for channels [k0, k1) of chunk
// tiles [tile0, tile1), A^T = [1 1 1 0; 0 1 -1 -1]; tiles past the map's
// right or bottom edge store only their pixels inside it.
template <typename V>
__attribute__((always_inline)) inline void OutputTransformBody(const ConvShape& s, const float* m,
                                                               const ConvEpilogue& e, int tile0,
                                                               int tile1, int k0, int k1,
                                                               float* out) {
  constexpr int kL = kLanes<V>;
  const int k = s.out_channels, oh = s.out_height(), ow = s.out_width();
  const int th = TileRows(s), tw = TileCols(s);
  const size_t plane = static_cast<size_t>(tile1 - tile0) * k;
  for (int tile = tile0; tile < tile1; ++tile) {
    const int b = tile / (th * tw), y0 = tile / tw % th * 2, x0 = tile % tw * 2;
    const int rows = std::min(2, oh - y0), cols = std::min(2, ow - x0);
    const float* src = m + static_cast<size_t>(tile - tile0) * k;
    for (int ch = k0; ch < k1; ch += kL) {
      V r[2][4];
      for (int j = 0; j < 4; ++j) {
        const V m0 = LoadVec<V>(src + j * plane + ch), m1 = LoadVec<V>(src + (4 + j) * plane + ch);
        const V m2 = LoadVec<V>(src + (8 + j) * plane + ch);
        const V m3 = LoadVec<V>(src + (12 + j) * plane + ch);
        r[0][j] = m0 + m1 + m2, r[1][j] = m1 - m2 - m3;
      }
      for (int a = 0; a < rows; ++a) {
        const V y[2] = {r[a][0] + r[a][1] + r[a][2], r[a][1] - r[a][2] - r[a][3]};
        for (int x = 0; x < cols; ++x) {
          const size_t o =
              ((static_cast<size_t>(b) * oh + y0 + a) * ow + x0 + x) * static_cast<size_t>(k) + ch;
          V v = y[x];
          if (e.bias) v += LoadVec<V>(e.bias + ch);
          if (e.residual) v += LoadVec<V>(e.residual + o);
          if (e.relu) v = v < 0.f ? V{} : v;
          StoreVec(out + o, v);
        }
      }
    }
  }
}

#define HYDRA_WINOGRAD_TRANSFORMS(name, attr, V)                                            \
  attr void name##Input(const ConvShape& s, const float* in, int t0, int t1, float* v) {    \
    InputTransformBody<V>(s, in, t0, t1, v);                                                \
  }                                                                                         \
  attr void name##Output(const ConvShape& s, const float* m, const ConvEpilogue& e, int t0, \
                         int t1, int k0, int k1, float* out) {                              \
    OutputTransformBody<V>(s, m, e, t0, t1, k0, k1, out);                                   \
  }

#if defined(__x86_64__) && defined(__GNUC__)
HYDRA_WINOGRAD_TRANSFORMS(Avx512, __attribute__((target("avx512f,avx512bw,avx512vl,fma"))), V16)
HYDRA_WINOGRAD_TRANSFORMS(Avx2, __attribute__((target("avx2,fma"))), V8)
#endif
HYDRA_WINOGRAD_TRANSFORMS(Baseline, , V4)
#undef HYDRA_WINOGRAD_TRANSFORMS

}  // namespace

bool WinogradSuits(const ConvShape& s) {
  if (s.kernel != 3 || s.stride != 1 || s.pad != 1 || s.in_channels <= 0 ||
      s.in_channels % kConvBlock != 0 || s.in_channels > kDirectConvMaxRow ||
      s.out_channels % kConvBlock != 0)
    return false;
  if (static_cast<long long>(s.in_channels) * s.out_channels > kWinogradMaxWeightPairs)
    return false;
  const long long covered = 4LL * TileRows(s) * TileCols(s);
  return covered * 4 <= 5LL * s.out_height() * s.out_width();  // <= 25% padding outputs
}

int WinogradTiles(const ConvShape& s) { return s.batch * TileRows(s) * TileCols(s); }

size_t WinogradWeightFloats(const ConvShape& s) {
  return static_cast<size_t>(kPositions) * s.out_channels * s.in_channels;
}

size_t WinogradScratchFloats(const ConvShape& s) {
  return static_cast<size_t>(kPositions) * kWinogradChunkTiles * (s.in_channels + s.out_channels);
}

void WinogradWeights(const ConvShape& s, const float* oihw, float* u) {
  // U = G g G^T, G = [1 0 0; 1/2 1/2 1/2; 1/2 -1/2 1/2; 0 0 1], in double.
  static constexpr double kG[4][3] = {{1, 0, 0}, {.5, .5, .5}, {.5, -.5, .5}, {0, 0, 1}};
  const int cin = s.in_channels, cout = s.out_channels;
  const ConvShape one = ConvShape{}.InChannels(cin).InSize(1, 1).OutChannels(cout);  // 1x1
  for (int o = 0; o < cout; ++o)
    for (int c = 0; c < cin; ++c) {
      double g[3][3];
      for (int ky = 0; ky < 3; ++ky)
        for (int kx = 0; kx < 3; ++kx) g[ky][kx] = oihw[OihwIndex(s, o, c, ky, kx)];
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
          double sum = 0;
          for (int ky = 0; ky < 3; ++ky)
            for (int kx = 0; kx < 3; ++kx) sum += kG[i][ky] * g[ky][kx] * kG[j][kx];
          u[static_cast<size_t>(4 * i + j) * cout * cin + ConvWeightIndex(one, o, c, 0, 0)] =
              static_cast<float>(sum);
        }
    }
}

void Conv2dWinogradRange(const KernelTable& k, const ConvShape& s, const float* in, const float* u,
                         const ConvEpilogue& e, int tile0, int tile1, int block0, int block1,
                         float* scratch, float* out) {
  const int cin = s.in_channels, cout = s.out_channels;
  float* v = scratch;
  float* m = scratch + static_cast<size_t>(kPositions) * kWinogradChunkTiles * cin;
  for (int t0 = tile0; t0 < tile1; t0 += kWinogradChunkTiles) {
    const int t1 = std::min(tile1, t0 + kWinogradChunkTiles), n = t1 - t0;
    k.winograd_input(s, in, t0, t1, v);
    // The tiles as a row of n pixels, a 1x1 conv.
    const ConvShape gemm = ConvShape{}.InChannels(cin).InSize(1, n).OutChannels(cout);
    for (int xi = 0; xi < kPositions; ++xi)
      Conv2dRange(k, gemm, v + static_cast<size_t>(xi) * n * cin,
                  u + static_cast<size_t>(xi) * cout * cin, ConvEpilogue{}, 0, n, block0, block1,
                  m + static_cast<size_t>(xi) * n * cout);
    k.winograd_output(s, m, e, t0, t1, block0 * kConvBlock, block1 * kConvBlock, out);
  }
}

}  // namespace hydra::fast

namespace hydra {

void InitConvWinograd([[maybe_unused]] CpuLevel level, KernelTable* t) {
  t->winograd_input = fast::BaselineInput;
  t->winograd_output = fast::BaselineOutput;
#if defined(__x86_64__) && defined(__GNUC__)
  if (HasAvx512(level)) {
    t->winograd_input = fast::Avx512Input;
    t->winograd_output = fast::Avx512Output;
  } else if (HasAvx2(level)) {
    t->winograd_input = fast::Avx2Input;
    t->winograd_output = fast::Avx2Output;
  }
#endif
}

}  // namespace hydra
