"""Convolution work of one tick, from the model config (for GFLOP/s figures).

Mirrors the runtime's trunk (runtime/net/program_builder.cc): ResNet-18 on
the crop of every camera plus the SpatialSoftmax 1x1 projection."""


def _out(size, kernel, stride, pad):
    return (size + 2 * pad - kernel) // stride + 1


def conv_flops(config):
    """2 x multiply-accumulates of every conv in one tick."""
    total = 0
    for cam in config["cameras"]:
        h, w = cam["crop_height"], cam["crop_width"]

        def conv(cin, cout, k, s, p):
            nonlocal h, w, total
            h, w = _out(h, k, s, p), _out(w, k, s, p)
            total += 2 * cout * cin * k * k * h * w

        conv(3, 64, 7, 2, 3)
        h, w = _out(h, 3, 2, 1), _out(w, 3, 2, 1)  # max pool
        ch = 64
        for layer in range(4):
            out = 64 << layer
            for block in range(2):
                stride = 2 if layer > 0 and block == 0 else 1
                h0, w0 = h, w
                if stride != 1 or ch != out:
                    conv(ch, out, 1, stride, 0)  # downsample, same output size as conv1
                    h, w = h0, w0
                conv(ch, out, 3, stride, 1)
                conv(out, out, 3, 1, 1)
                ch = out
        total += 2 * config["num_keypoints"] * 512 * h * w
    return total
