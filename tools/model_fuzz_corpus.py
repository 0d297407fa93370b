"""Writes the seed corpus of fuzz/network_fuzz.cpp: weight files of two tiny
SphereOcc networks, seeded by the PyTorch reference (sphereocc_ref), with
their configuration in the "sphereocc_config" metadata.

  python3 tools/model_fuzz_corpus.py OUT_DIR

resnet_dcn: a ResNet-50 with DCN in stage 4 (base channels 1); and
internimage: InternImage (channels 4, one block a level, MLP ratio 1) with
wrap_x padding and the xyz SER descriptor. Both on a 64 × 32 image and
4 × 4 × 4 voxels, CSRR and SER on, under 150 KB each, so that the fuzzer
builds and runs them in milliseconds. Deterministic (fixed seeds).
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference"))

from sphereocc_ref import config, init, store  # noqa: E402
from sphereocc_ref.model import SphereOcc  # noqa: E402


def tiny(**changes):
    c = config.tiny()
    c.depth = 50
    c.stem_channels, c.base_channels = 4, 1
    c.image_width, c.image_height = 64, 32
    c.grid_levels = ((4, 4, 4), (2, 2, 2), (1, 1, 1))
    c.csrr_regions = ((2, 2, 2), (1, 1, 1), (1, 1, 1))
    c.csrr_dims = 4
    c.fpn_channels = 8
    c.embed_dims = c.ffn_dims = (8, 8, 8)
    c.num_layers = (1, 1, 1)
    c.num_points = (1, 2, 1)
    c.num_heads = c.gn_groups = 2
    c.num_cams = c.num_feature_levels = 2
    c.conv_input = c.conv_output = (8,) * 7
    c.num_classes = 3
    for k, v in changes.items():
        setattr(c, k, v)
    c.validate()
    return c


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    internimage = config.tiny_sphereocc()
    cases = {
        "resnet_dcn": (tiny(stage_with_dcn=(False, False, False, True)), 1),
        "internimage": (tiny(backbone="internimage", pixel_order=internimage.pixel_order,
                             pixel_mean=internimage.pixel_mean, pixel_std=internimage.pixel_std,
                             internimage_channels=4, internimage_depths=(1, 1, 1, 1), internimage_mlp_ratio=1.0,
                             internimage_groups=(1, 2, 4, 8), padding="wrap_x", ser_descriptor="xyz"), 2),
    }
    for name, (c, seed) in cases.items():
        model = SphereOcc(c)
        init.initialise(model, seed)
        store.save(os.path.join(out, name + ".safetensors"), model.eval())


if __name__ == "__main__":
    main()
