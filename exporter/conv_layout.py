"""The blob's fp32 conv weight layout (runtime/kernels/kernels.h): blocked by
16 output channels, input channel next, stored as [Cout/16, k, k, Cin * 16]
(the blob's tensors have at most 4 dimensions), so the runtime's direct conv
loads the 16 weights one input value meets as one vector. Cout must be a
multiple of 16 (every ResNet-18 conv is)."""
import numpy as np

BLOCK = 16


def block_conv_weight(w):
    """[Cout, Cin, k, k] -> [Cout/16, k, k, Cin * 16]."""
    cout, cin, kh, kw = w.shape
    if cout % BLOCK:
        raise ValueError(f"conv weight {w.shape}: Cout must be a multiple of {BLOCK}")
    blocked = w.reshape(cout // BLOCK, BLOCK, cin, kh, kw).transpose(0, 3, 4, 2, 1)
    return np.ascontiguousarray(blocked.reshape(cout // BLOCK, kh, kw, cin * BLOCK))


def unblock_conv_weight(b):
    """[Cout/16, k, k, Cin * 16] -> [Cout, Cin, k, k]."""
    blocks, kh, kw, depth = b.shape
    five = np.asarray(b).reshape(blocks, kh, kw, depth // BLOCK, BLOCK)
    return np.ascontiguousarray(five.transpose(0, 4, 3, 1, 2).reshape(blocks * BLOCK, depth // BLOCK,
                                                                       kh, kw))
