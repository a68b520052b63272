#include "kernels/packing/weight_packing.h"

#include <cstring>

namespace hydra {

// Written in the blocked order, so the 16 source rows of a block stay in
// cache while every output line is written once.
template <class T>
void PackConvBlocked(const ConvShape& s, const T* oihw, T* blocked) {
  const size_t k2 = static_cast<size_t>(s.kernel) * s.kernel, patch = s.patch();
  for (int ob = 0; ob < s.out_channels / kConvBlock; ++ob) {
    const T* rows = oihw + static_cast<size_t>(ob) * kConvBlock * patch;
    for (size_t tap = 0; tap < k2; ++tap)
      for (int i = 0; i < s.in_channels; ++i)
        for (int o = 0; o < kConvBlock; ++o) *blocked++ = rows[o * patch + i * k2 + tap];
  }
}

template <class T>
void UnpackConvBlocked(const ConvShape& s, const T* blocked, T* oihw) {
  for (int o = 0; o < s.out_channels; ++o)
    for (int i = 0; i < s.in_channels; ++i)
      for (int ky = 0; ky < s.kernel; ++ky)
        for (int kx = 0; kx < s.kernel; ++kx)
          oihw[OihwIndex(s, o, i, ky, kx)] = blocked[ConvWeightIndex(s, o, i, ky, kx)];
}

template void PackConvBlocked(const ConvShape&, const float*, float*);
template void PackConvBlocked(const ConvShape&, const uint16_t*, uint16_t*);
template void UnpackConvBlocked(const ConvShape&, const float*, float*);
template void UnpackConvBlocked(const ConvShape&, const uint16_t*, uint16_t*);

size_t PackedConvRowPairValues(const ConvShape& s) {
  return static_cast<size_t>(s.out_channels) * s.kernel * ConvRowPairs(s) * 2;
}

void PackConvRowPairs(const ConvShape& s, const uint16_t* oihw, uint16_t* packed) {
  const int pairs = ConvRowPairs(s), row = s.kernel * s.in_channels;
  for (int o = 0; o < s.out_channels; ++o)
    for (int ky = 0; ky < s.kernel; ++ky)
      for (int v = 0; v < 2 * pairs; ++v) {
        const size_t at = ((static_cast<size_t>(o / kConvBlock) * s.kernel + ky) * pairs + v / 2) *
                              2 * kConvBlock +
                          (o % kConvBlock) * 2 + v % 2;
        packed[at] = v < row ? oihw[OihwIndex(s, o, v % s.in_channels, ky, v / s.in_channels)] : 0;
      }
}

namespace {

size_t Int8Index(const ConvShape& s, int o, int i, int ky, int kx) {
  return ((static_cast<size_t>(o) * s.kernel + ky) * s.kernel + kx) * s.int8_channels() + i;
}

int RowOctets(const ConvShape& s) { return (s.kernel * s.int8_channels() + 7) / 8; }

// Per 16 output channels and kernel row, the row's k * int8_channels() depth
// bytes (kx, then channel; padding zero) in groups of `g` bytes, the last one
// zero-filled past the row, each group 16 channels x g bytes.
void PackConvInt8Groups(const ConvShape& s, int g, const int8_t* oihw, int8_t* packed) {
  const int c4 = s.int8_channels(), row = s.kernel * c4, groups = (row + g - 1) / g;
  for (int o = 0; o < s.out_channels; ++o)
    for (int ky = 0; ky < s.kernel; ++ky)
      for (int v = 0; v < g * groups; ++v) {
        const size_t at = ((static_cast<size_t>(o / kConvBlock) * s.kernel + ky) * groups + v / g) *
                              g * kConvBlock +
                          (o % kConvBlock) * g + v % g;
        const int c = v % c4, kx = v / c4;
        packed[at] = v < row && c < s.in_channels ? oihw[OihwIndex(s, o, c, ky, kx)] : 0;
      }
}

}  // namespace

size_t PackedConvInt8Bytes(const ConvShape& s) {
  return static_cast<size_t>(s.out_channels) * s.int8_patch();
}

void PackConvInt8(const ConvShape& s, const int8_t* oihw, int8_t* packed) {
  std::memset(packed, 0, PackedConvInt8Bytes(s));
  for (int o = 0; o < s.out_channels; ++o)
    for (int i = 0; i < s.in_channels; ++i)
      for (int ky = 0; ky < s.kernel; ++ky)
        for (int kx = 0; kx < s.kernel; ++kx)
          packed[Int8Index(s, o, i, ky, kx)] = oihw[OihwIndex(s, o, i, ky, kx)];
}

void PackConvInt8Quads(const ConvShape& s, const int8_t* oihw, int8_t* packed) {
  PackConvInt8Groups(s, 4, oihw, packed);  // whole quads: int8_channels() is a multiple of 4
}

size_t PackedConvInt8OctetBytes(const ConvShape& s) {
  return static_cast<size_t>(s.out_channels) * s.kernel * RowOctets(s) * 8;
}

void PackConvInt8Octets(const ConvShape& s, const int8_t* oihw, int8_t* packed) {
  PackConvInt8Groups(s, 8, oihw, packed);
}

void UnpackConvInt8(const ConvShape& s, const int8_t* packed, int8_t* oihw) {
  for (int o = 0; o < s.out_channels; ++o)
    for (int i = 0; i < s.in_channels; ++i)
      for (int ky = 0; ky < s.kernel; ++ky)
        for (int kx = 0; kx < s.kernel; ++kx)
          oihw[OihwIndex(s, o, i, ky, kx)] = packed[Int8Index(s, o, i, ky, kx)];
}

template <class T>
void JoinRows(int rows, int a_cols, const T* a, int b_cols, const T* b, T* out) {
  for (int r = 0; r < rows; ++r) {
    T* row = out + static_cast<size_t>(r) * (a_cols + b_cols);
    std::memcpy(row, a + static_cast<size_t>(r) * a_cols, sizeof(T) * a_cols);
    std::memcpy(row + a_cols, b + static_cast<size_t>(r) * b_cols, sizeof(T) * b_cols);
  }
}

template void JoinRows(int, int, const float*, int, const float*, float*);
template void JoinRows(int, int, const uint16_t*, int, const uint16_t*, uint16_t*);
template void JoinRows(int, int, const int8_t*, int, const int8_t*, int8_t*);

void Int8RowSums(int rows, int cols, const int8_t* w, int32_t* sums) {
  for (int r = 0; r < rows; ++r) {
    int32_t sum = 0;
    for (int c = 0; c < cols; ++c) sum += w[static_cast<size_t>(r) * cols + c];
    sums[r] = sum;
  }
}

}  // namespace hydra
