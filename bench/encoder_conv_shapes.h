// The encoder's convs at the authors' 84x84 layout and at their robot's
// 216x288 crop (two cameras through one shared trunk: batch 2), for the
// kernel benchmarks.
#pragma once

#include "kernels/conv_shape.h"

namespace hydra::bench {

struct NamedShape {
  const char* name;
  ConvShape shape;
};

inline constexpr NamedShape kEncoderConvs[] = {
    {"84/conv1", {3, 84, 84, 64, 7, 2, 3, 2}},
    {"84/layer1", {64, 21, 21, 64, 3, 1, 1, 2}},
    {"84/layer2.down", {64, 21, 21, 128, 3, 2, 1, 2}},
    {"84/layer2", {128, 11, 11, 128, 3, 1, 1, 2}},
    {"84/layer3.down", {128, 11, 11, 256, 3, 2, 1, 2}},
    {"84/layer3", {256, 6, 6, 256, 3, 1, 1, 2}},
    {"84/layer4.down", {256, 6, 6, 512, 3, 2, 1, 2}},
    {"84/layer4", {512, 3, 3, 512, 3, 1, 1, 2}},
    {"216x288/conv1", {3, 216, 288, 64, 7, 2, 3, 2}},
    {"216x288/layer1", {64, 54, 72, 64, 3, 1, 1, 2}},
    {"216x288/layer2.down", {64, 54, 72, 128, 3, 2, 1, 2}},
    {"216x288/layer2", {128, 27, 36, 128, 3, 1, 1, 2}},
    {"216x288/layer3.down", {128, 27, 36, 256, 3, 2, 1, 2}},
    {"216x288/layer3", {256, 14, 18, 256, 3, 1, 1, 2}},
    {"216x288/layer4.down", {256, 14, 18, 512, 3, 2, 1, 2}},
    {"216x288/layer4", {512, 7, 9, 512, 3, 1, 1, 2}},
};

}  // namespace hydra::bench
