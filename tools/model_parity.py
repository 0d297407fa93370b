"""Oracle of tests/model/parity_test.cpp: the PyTorch reference of a weights
file run on the synthetic image of --seed in float32 and in float64.

Emits (tools/oracle_io.py) the image, the float32 input, and for every block
boundary `<name>` the float32 result `<name>` and the float64 result
`<name>.f64` (rounded to float32 for transport only after the error below was
measured), plus `<name>.f32_error` = max |f32 − f64| / max |f64|: how far
PyTorch's own float32 forward is from the float64 one. The C++ test holds
its float32 forward to the same exact standard.
"""
import argparse
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference"))
from oracle_io import emit, end  # noqa: E402
from sphereocc_ref import images, store  # noqa: E402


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
    model = model.double()
    model._geometry = [{k: (v.double() if v.dtype == torch.float32 else v) for k, v in g.items()}
                       for g in model._geometry]
    f64 = run(model, x.double())
    emit("image", image)
    emit("input", x.numpy())
    for name, a in f32.items():
        emit(name, a.numpy())
        if a.dtype == torch.float32:
            b = f64[name]
            emit(name + ".f64", b.numpy())
            scale = b.abs().max().item()
            emit(name + ".f32_error", np.array([(a.double() - b).abs().max().item() / max(scale, 1e-300)]))
    end()


if __name__ == "__main__":
    main()
