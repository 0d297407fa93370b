"""The loss curve as an 8-bit RGB PNG, drawn with numpy and written with zlib (no plotting library)."""
import struct
import zlib

import numpy as np


def write_png(path, rgb):
    """Writes an (H, W, 3) uint8 array as a PNG (filter 0 per row). Raises ValueError on another shape/dtype."""
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8 or rgb.shape[0] == 0 or rgb.shape[1] == 0:
        raise ValueError(f"write_png needs a non-empty (H, W, 3) uint8 array, got {rgb.shape} {rgb.dtype}")
    h, w, _ = rgb.shape
    raw = np.concatenate([np.zeros((h, 1), np.uint8), rgb.reshape(h, w * 3)], axis=1).tobytes()

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def loss_curve(losses, width=640, height=320, margin=24):
    """Returns: an RGB image of log10(loss) against iteration (grey: per iteration, blue: running mean of 25).

    Non-finite losses are skipped; fewer than 2 finite values give the empty frame.
    """
    image = np.full((height, width, 3), 255, np.uint8)
    image[margin:height - margin, margin] = image[height - margin, margin:width - margin] = 0
    y = np.log10(np.asarray([v for v in losses if np.isfinite(v) and v > 0], np.float64))
    if len(y) < 2:
        return image
    mean = np.convolve(y, np.ones(25) / 25, mode="valid") if len(y) >= 25 else y
    lo, hi = y.min(), y.max() if y.max() > y.min() else y.min() + 1

    def draw(values, offset, colour):
        xs = margin + 1 + (offset + np.arange(len(values))) * (width - 2 * margin - 2) / max(len(y) - 1, 1)
        ys = height - margin - 1 - (values - lo) / (hi - lo) * (height - 2 * margin - 2)
        for x0, y0, x1, y1 in zip(xs[:-1], ys[:-1], xs[1:], ys[1:]):
            steps = int(max(abs(x1 - x0), abs(y1 - y0))) + 1
            t = np.linspace(0, 1, steps)
            image[np.round(y0 + (y1 - y0) * t).astype(int), np.round(x0 + (x1 - x0) * t).astype(int)] = colour

    draw(y, 0, (170, 170, 170))
    draw(mean, (len(y) - len(mean)) // 2, (20, 60, 200))
    return image
