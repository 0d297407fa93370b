"""Oracle of tests/model/parity_test.cpp: the PyTorch reference of a weights
file run on the synthetic image of --seed in float32 and in float64.

Emits (tools/oracle_io.py) the image, the float32 input, and for every block
boundary `<name>` the float32 result `<name>` and the float64 result
`<name>.f64` (rounded to float32 for transport only after the error below was
measured), plus `<name>.f32_error` = max |f32 − f64| / max |f64|: how far
PyTorch's own float32 forward is from the float64 one. The C++ test holds
its float32 forward to the same exact standard.

Memory, because the test runs beside others under ctest -j: each block is
emitted as the float64 forward produces it and then dropped, and the float64
forward runs its 3-D convolutions in slices of the first spatial axis.
PyTorch has no fast float64 Conv3d: its fallback unfolds the whole input
(27 · C_in values per output voxel), 8.8 GB for the full-size decoder's last
convolution, where slices keep it below 0.5 GB. Every output value is the same
dot product either way.
"""
import argparse
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference"))
from oracle_io import emit, end  # noqa: E402
from sphereocc_ref import images, store  # noqa: E402


UNFOLD_BYTES = 1 << 29


def sliced_conv3d(conv, x):
    """conv(x) for a zero-padded, ungrouped, stride-1 nn.Conv3d, computed in
    slices of the depth axis whose unfolded input stays under UNFOLD_BYTES."""
    k, p = conv.kernel_size[0], conv.padding[0]
    per_slice = conv.weight[0].numel() * x.shape[3] * x.shape[4] * x.element_size()  # one output depth's unfold
    step = max(1, UNFOLD_BYTES // per_slice)
    depth = x.shape[2] + 2 * p - k + 1
    if step >= depth:
        return conv._conv_forward(x, conv.weight, conv.bias)
    padded = torch.nn.functional.pad(x, (0, 0, 0, 0, p, p))
    pieces = [torch.nn.functional.conv3d(padded[:, :, d:d + min(step, depth - d) + k - 1], conv.weight, conv.bias,
                                         padding=(0, conv.padding[1], conv.padding[2]))
              for d in range(0, depth, step)]
    return torch.cat(pieces, 2)


def slice_conv3d(model):
    for m in model.modules():
        if (isinstance(m, torch.nn.Conv3d) and m.stride == (1, 1, 1) and m.dilation == (1, 1, 1)
                and m.groups == 1 and m.padding_mode == "zeros"):
            m.forward = lambda x, m=m: sliced_conv3d(m, x)


def run(model, x):
    out = {}
    with torch.no_grad():
        model(x, lambda name, t: out.__setitem__(name, t.detach().clone()))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--weights", required=True)
    ap.add_argument("--seed", type=int, required=True)
    args = ap.parse_args()
    torch.set_num_threads(1)
    model = store.load(args.weights)
    c = model.config
    image = images.synthetic_image(c.image_width, c.image_height, args.seed)
    x = images.normalise(image, c)
    f32 = run(model, x)
    emit("image", image)
    emit("input", x.numpy())
    model = model.double()
    slice_conv3d(model)
    model._geometry = [{k: (v.double() if v.dtype == torch.float32 else v) for k, v in g.items()}
                       for g in model._geometry]

    def emit_block(name, b):
        a = f32.pop(name)
        emit(name, a.numpy())
        if a.dtype == torch.float32:
            scale = b.abs().max().item()
            emit(name + ".f32_error", np.array([(a.double() - b).abs().max().item() / max(scale, 1e-300)]))
            emit(name + ".f64", b.float().numpy())

    with torch.no_grad():
        model(x.double(), emit_block)
    for name, a in f32.items():
        emit(name, a.numpy())
    end()


if __name__ == "__main__":
    main()
