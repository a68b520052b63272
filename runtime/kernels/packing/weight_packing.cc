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

namespace {

// Per 16 output channels and kernel row, the row's k * stride values (kx,
// then `stride` channels per tap, those past Cin zero) in groups of `g`, the
// last one zero-filled past the row, each group 16 channels x g values.
template <typename T>
void PackRowGroups(const ConvShape& s, int stride, int g, const T* oihw, T* packed) {
  const int row = s.kernel * stride, groups = (row + g - 1) / g;
  for (int o = 0; o < s.out_channels; ++o)
    for (int ky = 0; ky < s.kernel; ++ky)
      for (int v = 0; v < g * groups; ++v) {
        const size_t at = ((static_cast<size_t>(o / kConvBlock) * s.kernel + ky) * groups + v / g) *
                              g * kConvBlock +
                          (o % kConvBlock) * g + v % g;
        const int c = v % stride, kx = v / stride;
        packed[at] = v < row && c < s.in_channels ? oihw[OihwIndex(s, o, c, ky, kx)] : T{0};
      }
}

}  // namespace

void PackConvRowPairs(const ConvShape& s, const uint16_t* oihw, uint16_t* packed) {
  PackRowGroups(s, s.in_channels, 2, oihw, packed);
}

size_t PackedConvRowQuadValues(const ConvShape& s) {
  return static_cast<size_t>(s.out_channels) * s.kernel * ConvRowQuads(s) * 4;
}

void PackConvRowQuads(const ConvShape& s, const uint16_t* oihw, uint16_t* packed) {
  PackRowGroups(s, s.in_channels, 4, oihw, packed);
}

namespace {

size_t Int8Index(const ConvShape& s, int o, int i, int ky, int kx) {
  return ((static_cast<size_t>(o) * s.kernel + ky) * s.kernel + kx) * s.int8_channels() + i;
}

int RowOctets(const ConvShape& s) { return (s.kernel * s.int8_channels() + 7) / 8; }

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
  // Whole quads: int8_channels() is a multiple of 4.
  PackRowGroups(s, s.int8_channels(), 4, oihw, packed);
}

size_t PackedConvInt8OctetBytes(const ConvShape& s) {
  return static_cast<size_t>(s.out_channels) * s.kernel * RowOctets(s) * 8;
}

void PackConvInt8Octets(const ConvShape& s, const int8_t* oihw, int8_t* packed) {
  PackRowGroups(s, s.int8_channels(), 8, oihw, packed);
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
