"""Every knob of the SphereOcc forward pass (docs/spec.md §4).

Conventions: grid levels are (X, Y, Z) voxel counts, finest first, over
`point_cloud_range` = (x_min, y_min, z_min, x_max, y_max, z_max) in metres;
the decoder output is twice the finest level in every axis. Images are W x H.
A Config is plain data: `to_json` / `from_json` round-trip it exactly, and
the same JSON is stored in every weights file ("__metadata__" entry
"sphereocc_config") so that a weights file says which network it belongs to.
"""
import dataclasses
import json
import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

# Stage blocks of mmdet's ResNet (arch_settings) and the block kind.
RESNET_STAGES = {18: ("basic", (2, 2, 2, 2)), 34: ("basic", (3, 4, 6, 3)),
                 50: ("bottleneck", (3, 4, 6, 3)), 101: ("bottleneck", (3, 4, 23, 3))}


BACKBONES = ("resnet", "internimage")
CAFFE_MEAN_BGR = (103.530, 116.280, 123.675)
IMAGENET_MEAN_RGB = (123.675, 116.28, 103.53)
IMAGENET_STD_RGB = (58.395, 57.12, 57.375)


@dataclass
class Config:
    # Backbone: 'resnet' (mmdet ResNet, caffe style, frozen BN, DCNv2) or
    # 'internimage' (OpenGVLab InternImage, DCNv3); three outputs at strides 8, 16, 32.
    backbone: str = "resnet"
    # Preprocessing: the channel order of the network input ('bgr' or 'rgb'),
    # and per-channel mean and std in that order: input = (pixel - mean) / std.
    pixel_order: str = "bgr"
    pixel_mean: Tuple[float, float, float] = CAFFE_MEAN_BGR
    pixel_std: Tuple[float, float, float] = (1.0, 1.0, 1.0)
    # ResNet (outputs of stages 2-4).
    depth: int = 101
    stem_channels: int = 64
    base_channels: int = 64
    stage_with_dcn: Tuple[bool, bool, bool, bool] = (False, False, True, True)
    # InternImage (upstream's knobs; layer_scale None is off, post_norm drops
    # the stage-output norms); out_indices pick the three levels the FPN takes.
    internimage_channels: int = 64
    internimage_depths: Tuple[int, ...] = (4, 4, 18, 4)
    internimage_groups: Tuple[int, ...] = (4, 8, 16, 32)
    internimage_mlp_ratio: float = 4.0
    internimage_layer_scale: Optional[float] = None
    internimage_post_norm: bool = True
    internimage_offset_scale: float = 1.0
    internimage_out_indices: Tuple[int, ...] = (1, 2, 3)
    # Input image and camera (docs/spec.md §1): network input size, elevation range.
    image_width: int = 2496
    image_height: int = 512
    phi_min: float = -0.815
    phi_max: float = 1.5707963267948966
    # Image content size (W_img, H_img) inside a right/bottom zero-padded
    # input, or None when the input is all content (the default).
    content_size: Optional[Tuple[int, int]] = None
    # With content_size: True keeps upstream's normalisation (reference points
    # normalised by the content size but used on the padded map); False moves
    # them onto the content (s scaled by content / input size).
    upstream_normalisation: bool = True
    # Voxel grids (docs/spec.md §3).
    point_cloud_range: Tuple[float, ...] = (-50.0, -50.0, -5.0, 50.0, 50.0, 3.0)
    grid_levels: Tuple[Tuple[int, int, int], ...] = ((100, 100, 8), (50, 50, 4), (25, 25, 2))
    # Neck and lifting.
    fpn_channels: int = 512
    embed_dims: Tuple[int, ...] = (64, 128, 256)
    ffn_dims: Tuple[int, ...] = (128, 256, 512)
    num_layers: Tuple[int, ...] = (1, 3, 6)
    num_points: Tuple[int, ...] = (2, 4, 8)
    num_heads: int = 8
    num_cams: int = 6            # rows of cams_embeds (row 0 used)
    num_feature_levels: int = 4  # rows of level_embeds (row 0 used)
    gn_groups: int = 16
    # CSRR (paper §CSRR).
    csrr: bool = True
    csrr_dims: int = 16
    csrr_kernel: int = 1
    csrr_regions: Tuple[Tuple[int, int, int], ...] = ((5, 5, 2), (5, 5, 2), (5, 5, 2))
    # SER (paper §SER).
    ser: bool = True
    ser_descriptor: str = "rtz"  # 'rtz' [rho, z, sin, cos] or 'xyz' [x, y, z]
    # Padding of the lifting and SER samplers: 'zeros' or 'wrap_x'.
    padding: str = "zeros"
    # Decoder (upstream OccHead) and heads.
    conv_input: Tuple[int, ...] = (256, 256, 128, 128, 64, 64, 64)
    conv_output: Tuple[int, ...] = (256, 128, 128, 64, 64, 64, 32)
    upsample_strides: Tuple[int, ...] = (1, 2, 1, 2, 1, 2, 1)
    out_indices: Tuple[int, ...] = (0, 2, 4, 6)
    num_classes: int = 10  # C + 1, class 0 = empty

    @property
    def levels(self) -> int:
        return len(self.grid_levels)

    def backbone_channels(self) -> List[int]:
        """Returns: the channels of the three backbone outputs (C3, C4, C5)."""
        if self.backbone == "internimage":
            return [self.internimage_channels * 2 ** i for i in self.internimage_out_indices]
        block, _ = RESNET_STAGES[self.depth]
        expansion = 4 if block == "bottleneck" else 1
        return [self.base_channels * 2 ** i * expansion for i in (1, 2, 3)]

    def backbone_name(self) -> str:
        """Returns: "ResNet-101" or "InternImage (channels 64, depths 4-4-18-4)"."""
        if self.backbone != "internimage":
            return f"ResNet-{self.depth}"
        depths = "-".join(str(n) for n in self.internimage_depths)
        return f"InternImage (channels {self.internimage_channels}, depths {depths})"

    def output_size(self) -> Tuple[int, int, int]:
        """Returns: the voxel counts of the finest decoder output (2 x level 0)."""
        return tuple(2 * n for n in self.grid_levels[0])

    def validate(self):
        """Raises ValueError naming the first knob that is out of range or inconsistent."""
        def need(ok, what):
            if not ok:
                raise ValueError(f"config: {what}")
        need(self.backbone in BACKBONES, f"backbone '{self.backbone}' is not one of {list(BACKBONES)}")
        need(self.pixel_order in ("bgr", "rgb"), f"pixel_order '{self.pixel_order}' is not bgr or rgb")
        need(len(self.pixel_mean) == 3 and len(self.pixel_std) == 3
             and all(math.isfinite(v) for v in self.pixel_mean)
             and all(math.isfinite(v) and v > 0 for v in self.pixel_std),
             "pixel_mean and pixel_std need 3 finite values, std positive")
        if self.backbone == "internimage":
            self._validate_internimage(need)
        need(self.depth in RESNET_STAGES, f"depth {self.depth} is not one of {sorted(RESNET_STAGES)}")
        need(len(self.stage_with_dcn) == 4, "stage_with_dcn needs 4 flags")
        need(RESNET_STAGES[self.depth][0] == "bottleneck" or not any(self.stage_with_dcn),
             "DCN needs a Bottleneck ResNet (depth 50 or 101), as mmdet's BasicBlock has none")
        need(self.stem_channels > 0 and self.base_channels > 0, "stem/base channels must be positive")
        need(self.image_width > 0 and self.image_height > 0 and self.image_width % 32 == 0
             and self.image_height % 32 == 0,
             f"image {self.image_width}x{self.image_height} must be positive multiples of 32")
        need(-1.5707963267948966 <= self.phi_min < self.phi_max <= 1.5707963267948966,
             "need -pi/2 <= phi_min < phi_max <= pi/2")
        if self.content_size is not None:
            w, h = self.content_size
            need(0 < w <= self.image_width and 0 < h <= self.image_height,
                 f"content_size {self.content_size} must fit the image")
            need(self.padding == "zeros" or tuple(self.content_size) == (self.image_width, self.image_height),
                 "wrap_x needs the content to fill the image width (no padding)")
        r = self.point_cloud_range
        need(len(r) == 6 and all(math.isfinite(v) for v in r) and all(r[i] < r[i + 3] for i in range(3)),
             "point_cloud_range needs finite min < max")
        n = self.levels
        need(n == 3, "the decoder of docs/spec.md §4 takes exactly 3 grid levels")
        for name in ("embed_dims", "ffn_dims", "num_layers", "num_points", "csrr_regions"):
            need(len(getattr(self, name)) == n, f"{name} needs one entry per grid level")
        for l in range(1, n):
            need(all(2 * a == b for a, b in zip(self.grid_levels[l], self.grid_levels[l - 1])),
                 f"grid level {l} {self.grid_levels[l]} must be half of level {l - 1}")
        for l, d in enumerate(self.embed_dims):
            need(d % self.num_heads == 0, f"embed_dims[{l}] = {d} is not divisible by {self.num_heads} heads")
            need(d % self.gn_groups == 0, f"embed_dims[{l}] = {d} is not divisible by {self.gn_groups} groups")
            need(self.num_layers[l] >= 1 and self.num_points[l] >= 1, f"level {l} needs layers and points")
            need(all(g % rg == 0 for g, rg in zip(self.grid_levels[l], self.csrr_regions[l])),
                 f"csrr_regions[{l}] {self.csrr_regions[l]} does not divide level {self.grid_levels[l]}")
        need(self.csrr_kernel % 2 == 1, "csrr_kernel must be odd")
        need(self.ser_descriptor in ("rtz", "xyz"), f"ser_descriptor '{self.ser_descriptor}' is not rtz or xyz")
        need(self.padding in ("zeros", "wrap_x"), f"padding '{self.padding}' is not zeros or wrap_x")
        k = len(self.conv_output)
        need(len(self.conv_input) == k and len(self.upsample_strides) == k and k == 7,
             "conv_input, conv_output, upsample_strides need 7 entries")
        need(tuple(self.out_indices) == (0, 2, 4, 6), "out_indices must be (0, 2, 4, 6)")
        need(self.conv_input[0] == self.embed_dims[2], "conv_input[0] must equal embed_dims[2]")
        for i in range(1, k):
            need(self.conv_input[i] == self.conv_output[i - 1], f"conv_input[{i}] != conv_output[{i - 1}]")
        need(self.conv_output[1] == self.embed_dims[1] and self.conv_output[3] == self.embed_dims[0],
             "the skips need conv_output[1] == embed_dims[1] and conv_output[3] == embed_dims[0]")
        need(all(c % self.gn_groups == 0 for c in self.conv_output), "conv_output not divisible by gn_groups")
        need(all(s in (1, 2) for s in self.upsample_strides) and sum(s == 2 for s in self.upsample_strides) == 3,
             "upsample_strides must hold 1s and three 2s")
        need(self.num_classes >= 2, "num_classes must be at least 2")

    def _validate_internimage(self, need):
        d, g = self.internimage_depths, self.internimage_groups
        need(self.internimage_channels > 0 and self.internimage_channels % 2 == 0,
             "internimage_channels must be positive and even")
        need(len(d) >= 3 and len(g) == len(d), "internimage_depths and internimage_groups need one entry per level")
        need(all(n >= 1 for n in d), "internimage_depths must be positive")
        for i, groups in enumerate(g):
            need(groups >= 1 and (self.internimage_channels * 2 ** i) % groups == 0,
                 f"internimage_groups[{i}] = {groups} does not divide the level's channels")
        need(self.internimage_mlp_ratio > 0 and int(self.internimage_channels * self.internimage_mlp_ratio) > 0,
             "internimage_mlp_ratio must be positive")
        need(self.internimage_layer_scale is None or math.isfinite(self.internimage_layer_scale),
             "internimage_layer_scale must be finite or null")
        need(math.isfinite(self.internimage_offset_scale), "internimage_offset_scale must be finite")
        o = tuple(self.internimage_out_indices)
        need(len(o) == 3 and all(0 <= i < len(d) for i in o) and list(o) == sorted(set(o))
             and all(b == a + 1 for a, b in zip(o, o[1:])) and o[0] >= 1,
             "internimage_out_indices must be 3 consecutive levels from level 1 on (strides 8, 16, 32)")

    def to_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), sort_keys=True)

    @staticmethod
    def from_json(text: str) -> "Config":
        """Raises ValueError on unknown keys or an invalid configuration."""
        data = json.loads(text)
        if not isinstance(data, dict):
            raise ValueError("config: JSON must be an object")
        known = {f.name: f for f in dataclasses.fields(Config)}
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise ValueError(f"config: unknown keys {unknown}")
        defaults = Config()
        for key, value in data.items():
            data[key] = _as_tuples(value) if isinstance(getattr(defaults, key), tuple) or (
                key == "content_size") else value
            if key == "internimage_layer_scale" and value is not None:
                data[key] = float(value)
        config = Config(**data)
        config.validate()
        return config


def _as_tuples(value):
    if isinstance(value, list):
        return tuple(_as_tuples(v) for v in value)
    return value


def baseline() -> Config:
    """docs/spec.md §4 defaults: ResNet-101-DCN, 2496x512, 200x200x16 output, CSRR and SER on."""
    return Config()


def sphereocc() -> Config:
    """The paper's final SphereOcc: baseline() with the InternImage-T backbone, ImageNet RGB normalisation.

    InternImage-T (channels 64, depths 4-4-18-4, groups 4-8-16-32, mlp_ratio 4,
    offset_scale 1) with layer_scale off and post_norm on, no head; the FPN
    takes levels 1-3 (128, 256, 512 channels) to 512.
    """
    return dataclasses.replace(Config(), backbone="internimage", pixel_order="rgb",
                               pixel_mean=IMAGENET_MEAN_RGB, pixel_std=IMAGENET_STD_RGB)


def tiny() -> Config:
    """The CI parity configuration: every block present, forward well under a second.

    A ResNet-50 of base width 16 with DCN in stages 3 and 4, a 256x64 image,
    levels 20x20x4 / 10x10x2 / 5x5x1 (output 40x40x8) over +-20 m, CSRR and
    SER on. The camera's lower edge is raised to -0.5 rad so that every
    level has invisible queries (3.5 %, 2 %, 12 %).
    """
    return dataclasses.replace(
        Config(), depth=50, stem_channels=16, base_channels=16, image_width=256, image_height=64,
        phi_min=-0.5, point_cloud_range=(-20.0, -20.0, -5.0, 20.0, 20.0, 3.0),
        grid_levels=((20, 20, 4), (10, 10, 2), (5, 5, 1)), fpn_channels=64,
        embed_dims=(16, 32, 64), ffn_dims=(32, 64, 128),
        csrr_regions=((5, 5, 2), (5, 5, 2), (5, 5, 1)),
        conv_input=(64, 32, 32, 16, 16, 16, 16), conv_output=(32, 32, 16, 16, 16, 16, 16))


def tiny_sphereocc() -> Config:
    """tiny() with an InternImage backbone: channels 16, depths 1-1-2-1, groups 2-4-8-16, RGB ImageNet input."""
    return dataclasses.replace(
        tiny(), backbone="internimage", pixel_order="rgb", pixel_mean=IMAGENET_MEAN_RGB,
        pixel_std=IMAGENET_STD_RGB, internimage_channels=16, internimage_depths=(1, 1, 2, 1),
        internimage_groups=(2, 4, 8, 16))


# "full" is the former name of "baseline".
PRESETS = {"sphereocc": sphereocc, "baseline": baseline, "full": baseline, "tiny": tiny,
           "tiny_sphereocc": tiny_sphereocc}


def load(name_or_path: str) -> Config:
    """Returns: a preset by name (sphereocc, baseline, full, tiny, tiny_sphereocc) or the Config in a JSON file."""
    if name_or_path in PRESETS:
        config = PRESETS[name_or_path]()
        config.validate()
        return config
    try:
        with open(name_or_path, "r", encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise ValueError(f"config: cannot read {name_or_path}: {e.strerror}") from None
    try:
        return Config.from_json(text)
    except (ValueError, TypeError) as e:
        raise ValueError(f"{name_or_path}: {e}") from None
