// SpatialSoftmax: a 1x1 conv of one [H][W][C] image to K maps,
// softmax(. / temperature) over H*W, expected (x, y) on linspace(-1, 1)
// grids; out[2k] = x_k, out[2k + 1] = y_k. `weight` is [K, C].
#pragma once

#include "kernels/kernel_table.h"

namespace hydra {

namespace ref {
void SpatialSoftmax(int channels, int height, int width, int keypoints, float temperature,
                    const float* in, const float* weight, const float* bias, float* out);
}  // namespace ref

namespace fast {
// The same with the keypoint conv (the table's softmax_logits) computed once
// into `logits` (keypoints * height * width floats).
void SpatialSoftmax(const KernelTable& t, int channels, int height, int width, int keypoints,
                    float temperature, const float* in, const float* weight, const float* bias,
                    float* logits, float* out);
}  // namespace fast

}  // namespace hydra
