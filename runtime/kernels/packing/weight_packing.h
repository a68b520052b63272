// Weight layouts. The blob (format 3) holds canonical layouts: conv weights
// OIHW, [Cout][Cin][k][k]; linears [out][in]; an LSTM layer as PyTorch's
// weight_ih [4H][in], weight_hh [4H][H] and two biases. Each kernel family
// packs what it needs from them at load (net/program_builder.cc), into the
// program's one weights buffer; the reference kernels read the canonical
// layouts themselves. Unpack* turn the old kernel layouts of format 1 and 2
// blobs back into canonical ones.
#pragma once

#include <cstddef>
#include <cstdint>

#include "kernels/conv_shape.h"

namespace hydra {

// Element (o, i, ky, kx) of a canonical conv weight.
inline size_t OihwIndex(const ConvShape& s, int o, int i, int ky, int kx) {
  return ((static_cast<size_t>(o) * s.in_channels + i) * s.kernel + ky) * s.kernel + kx;
}

// The fast f32 / f16 convs' layout, blocked by kConvBlock output channels:
// element (o, i, ky, kx) at ConvWeightIndex (kernels/conv_shape.h);
// s.out_channels * s.patch() values. T is float or uint16_t (half bits).
template <class T>
void PackConvBlocked(const ConvShape& s, const T* oihw, T* blocked);
template <class T>
void UnpackConvBlocked(const ConvShape& s, const T* blocked, T* oihw);

// The bf16 and int16 convs' layout (kernels/conv2d_bf16.h, conv2d_int16.h),
// blocked by kConvBlock output channels, each kernel row's k * Cin values in
// pairs: [Cout / 16][k][ConvRowPairs(s)][16][2] 16-bit values (bf16 or int16
// bits), pair j of row ky holding row
// values 2j and 2j + 1 (value v is tap kx = v / Cin, channel v % Cin; zero past
// the row), so one 64-byte vector is the pair's weights for 16 channels.
inline int ConvRowPairs(const ConvShape& s) { return (s.kernel * s.in_channels + 1) / 2; }
size_t PackedConvRowPairValues(const ConvShape& s);
void PackConvRowPairs(const ConvShape& s, const uint16_t* oihw, uint16_t* packed);
// The same in quads for aarch64 BFMMLA: [Cout / 16][k][ConvRowQuads(s)][16][4]
// (zero past the row), so a 128-bit vector holds a channel pair's quad.
inline int ConvRowQuads(const ConvShape& s) { return (s.kernel * s.in_channels + 3) / 4; }
size_t PackedConvRowQuadValues(const ConvShape& s);
void PackConvRowQuads(const ConvShape& s, const uint16_t* oihw, uint16_t* packed);

// The int8 conv GEMM's layout: [Cout][k][k][int8_channels()], input channel
// fastest, zero weights in the padding channels; s.out_channels *
// s.int8_patch() bytes.
size_t PackedConvInt8Bytes(const ConvShape& s);
void PackConvInt8(const ConvShape& s, const int8_t* oihw, int8_t* packed);
void UnpackConvInt8(const ConvShape& s, const int8_t* packed, int8_t* oihw);
// The direct int8 conv's layout, as PackConvRowPairs with quads: per 16
// output channels and kernel row, the row's k * int8_channels() depth bytes
// (kx, then channel; padding zero) in quads, each quad 16 channels x 4 bytes;
// PackedConvInt8Bytes(s) bytes (Cout a multiple of 16).
void PackConvInt8Quads(const ConvShape& s, const int8_t* oihw, int8_t* packed);
// The same in octets for aarch64 USMMLA: per 16 output channels and kernel
// row, the row's depth bytes in octets (the last one zero-filled when the row
// ends half way), each octet 16 channels x 8 bytes, so a vector holds a
// channel pair; PackedConvInt8OctetBytes(s) bytes (Cout a multiple of 16).
size_t PackedConvInt8OctetBytes(const ConvShape& s);
void PackConvInt8Octets(const ConvShape& s, const int8_t* oihw, int8_t* packed);

// out[r] = [a[r] | b[r]]: rows x (a_cols + b_cols), the LSTM's [W_ih | W_hh]
// for one GEMV over [x; h].
template <class T>
void JoinRows(int rows, int a_cols, const T* a, int b_cols, const T* b, T* out);

// sums[r] = the sum of row r of the int8 matrix w (rows x cols).
void Int8RowSums(int rows, int cols, const int8_t* w, int32_t* sums);

}  // namespace hydra
