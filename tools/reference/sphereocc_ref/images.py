"""ERP images: reading (.png, .ppm, .npy), a seeded synthetic panorama, and normalisation.

Images are uint8 arrays (H, W, 3), RGB. Every reader treats its file as
hostile: the header is checked (signature, dimensions at most MAX_SIDE each,
channel count, sample depth, payload size) before pixels are decoded, and a
bad file raises ImageError naming the file and the problem.
"""
import os
import struct

import numpy as np
import torch

MAX_SIDE = 1 << 14
MAX_FILE_BYTES = 1 << 30


class ImageError(ValueError):
    pass


def _check_size(path, width, height):
    if not (0 < width <= MAX_SIDE and 0 < height <= MAX_SIDE):
        raise ImageError(f"{path}: image size {width}x{height} is outside 1..{MAX_SIDE}")


def _read_png(path, data):
    if len(data) < 33 or data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        raise ImageError(f"{path}: not a PNG file (bad signature or no IHDR first)")
    width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", data[16:29])
    _check_size(path, width, height)
    if depth != 8 or colour not in (2, 6):
        raise ImageError(f"{path}: PNG must be 8-bit RGB or RGBA (bit depth {depth}, colour type {colour})")
    import torchvision.io
    try:
        image = torchvision.io.decode_png(torch.frombuffer(bytearray(data), dtype=torch.uint8),
                                          torchvision.io.ImageReadMode.RGB)
    except RuntimeError as e:
        raise ImageError(f"{path}: corrupt PNG: {str(e).splitlines()[0]}") from None
    if tuple(image.shape) != (3, height, width):
        raise ImageError(f"{path}: PNG decoded to {tuple(image.shape)}, header says {width}x{height}")
    return image.permute(1, 2, 0).numpy().copy()


def _read_ppm(path, data):
    # Binary PPM (P6): "P6" whitespace width height maxval, one whitespace, pixels; '#' comments.
    fields, pos = [], 2
    if data[:2] != b"P6":
        raise ImageError(f"{path}: not a binary PPM (P6) file")
    while len(fields) < 3:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if pos < len(data) and data[pos:pos + 1] == b"#":
            while pos < len(data) and data[pos:pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < len(data) and data[pos:pos + 1].isdigit():
            pos += 1
        if start == pos or pos - start > 9:
            raise ImageError(f"{path}: malformed PPM header")
        fields.append(int(data[start:pos]))
    if pos >= len(data) or not data[pos:pos + 1].isspace():
        raise ImageError(f"{path}: malformed PPM header")
    width, height, maxval = fields
    _check_size(path, width, height)
    if maxval != 255:
        raise ImageError(f"{path}: PPM maxval {maxval} is not 255")
    pixels = data[pos + 1:]
    if len(pixels) != width * height * 3:
        raise ImageError(f"{path}: PPM holds {len(pixels)} pixel bytes, {width}x{height} needs {width * height * 3}")
    return np.frombuffer(pixels, dtype=np.uint8).reshape(height, width, 3).copy()


def _read_npy(path):
    try:
        array = np.load(path, allow_pickle=False, mmap_mode="r")
    except (ValueError, OSError, EOFError) as e:
        raise ImageError(f"{path}: not a readable .npy file: {e}") from None
    if array.dtype != np.uint8 or array.ndim != 3 or array.shape[2] != 3:
        raise ImageError(f"{path}: .npy image must be uint8 (H, W, 3), got {array.dtype} {array.shape}")
    _check_size(path, array.shape[1], array.shape[0])
    return np.array(array)


def read_image(path):
    """Returns: the uint8 (H, W, 3) RGB image in `path` (.png, .ppm or .npy, by extension).

    Raises ImageError naming the file for an unknown extension, an unreadable
    or malformed file, a size outside 1..MAX_SIDE, or an unsupported format.
    """
    lower = str(path).lower()
    if lower.endswith(".npy"):
        return _read_npy(path)
    if not lower.endswith((".png", ".ppm")):
        raise ImageError(f"{path}: unknown image extension (want .png, .ppm or .npy)")
    try:
        if os.path.getsize(path) > MAX_FILE_BYTES:
            raise ImageError(f"{path}: file larger than {MAX_FILE_BYTES} bytes")
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise ImageError(f"{path}: cannot read: {e.strerror}") from None
    return _read_png(path, data) if lower.endswith(".png") else _read_ppm(path, data)


def write_ppm(path, image):
    """Writes a uint8 (H, W, 3) RGB image as binary PPM."""
    h, w, _ = image.shape
    with open(path, "wb") as f:
        f.write(f"P6\n{w} {h}\n255\n".encode())
        f.write(np.ascontiguousarray(image, dtype=np.uint8).tobytes())


def synthetic_image(width, height, seed):
    """Returns: a seeded uint8 (H, W, 3) panorama: smooth structure plus noise, periodic in x.

    Low-frequency sinusoids with whole periods across the width (so column
    W - 1 continues into column 0, as in a real ERP image) plus uniform noise.
    Raises ImageError for a side outside 1..MAX_SIDE.
    """
    _check_size("synthetic image", width, height)
    rng = np.random.default_rng(seed)
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    image = np.full((height, width, 3), 128.0)
    for _ in range(6):
        kx, ky = rng.integers(1, 8), rng.uniform(0.5, 6)
        phase = rng.uniform(0, 2 * np.pi, size=2)
        amplitude = rng.uniform(10, 40, size=3)
        wave = np.sin(2 * np.pi * kx * u[None, :] + phase[0]) * np.cos(np.pi * ky * v[:, None] + phase[1])
        image += wave[..., None] * amplitude
    image += rng.uniform(-20, 20, size=image.shape)
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def normalise(image, config):
    """Returns: the network input (1, 3, H, W) float32 of an RGB uint8 (H, W, 3) image:
    the channels in config.pixel_order, (pixel - pixel_mean) / pixel_std.

    Every uint8 value is valid; an empty image gives an empty tensor.
    """
    ordered = image[..., ::-1] if config.pixel_order == "bgr" else image
    x = torch.from_numpy(np.ascontiguousarray(ordered)).to(torch.float32)
    x = (x - torch.tensor(config.pixel_mean, dtype=torch.float32)) / torch.tensor(config.pixel_std,
                                                                                 dtype=torch.float32)
    return x.permute(2, 0, 1)[None].contiguous()
