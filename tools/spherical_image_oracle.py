"""numpy reference of the 360° image operations, written from the conventions
of docs/spherical_images.md (not from the C++ code).

Frames (docs/spec.md §1): x forward, y left, z up; θ = atan2(y, x),
φ = asin(z / r); ERP u = (θ + π) / 2π · W, v = (φ_max − φ) / (φ_max − φ_min) · H,
pixel (i, j) centred at (j + 0.5, i + 0.5). Taps read pixel-index coordinates
(centre of pixel k at k). This reference pads simply: columns of an ERP wrap,
rows are clamped, a cube face's taps are clamped to the face. The arrays it
prints (tools/oracle_io.py) are `input`, `output`, and `comparable`, 1 where
the result does not depend on that padding (no tap beyond a pole row or a
face edge, no nearest tap within 1e-3 px of a rounding tie) and the C++ must
agree; p2e also prints `covered`.

usage: spherical_image_oracle.py OP key=value ...
  OP: e2c c2e e2p p2e rotate resample
  common keys: w h c (input size/channels), dtype u1|f4, mode nearest|bilinear|bicubic, seed
  e2c: face;  c2e: face (input n x 6n), ow oh;  e2p: pw ph hfov vfov yaw pitch roll (radians)
  p2e: as e2p, ow oh;  rotate: yaw pitch roll;  resample: ow oh in_min in_max out_min out_max
"""
import sys

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from oracle_io import emit, end  # noqa: E402

A = -0.75  # Keys' cubic


def kernel(mode, p):
    """First tap index and weights [..., k] of coordinates p on one axis."""
    if mode == "nearest":
        return np.floor(p + 0.5).astype(np.int64), np.ones(p.shape + (1,))
    f = np.floor(p)
    t = p - f
    if mode == "bilinear":
        return f.astype(np.int64), np.stack([1 - t, t], -1)
    d = np.stack([t + 1, t, 1 - t, 2 - t], -1)  # distances to the four taps
    w = np.where(d <= 1, (A + 2) * d ** 3 - (A + 3) * d ** 2 + 1, A * d ** 3 - 5 * A * d ** 2 + 8 * A * d - 4 * A)
    return f.astype(np.int64) - 1, w


def tie_free(mode, x, y):
    if mode != "nearest":
        return np.ones(x.shape, bool)
    fx, fy = x + 0.5 - np.floor(x + 0.5), y + 0.5 - np.floor(y + 0.5)
    return (np.minimum(fx, 1 - fx) > 1e-3) & (np.minimum(fy, 1 - fy) > 1e-3)


def sample(img, x, y, mode, wrap_x):
    """Interpolates img [H, W, C] at pixel-index coordinates; returns values and
    whether every tap lay inside without padding (rows always, columns unless wrapped)."""
    h, w = img.shape[:2]
    c0, wx = kernel(mode, x)
    r0, wy = kernel(mode, y)
    k = wx.shape[-1]
    out = np.zeros(x.shape + (img.shape[2],))
    inside = (r0 >= 0) & (r0 + k <= h)
    if not wrap_x:
        inside &= (c0 >= 0) & (c0 + k <= w)
    for a in range(k):
        rows = np.clip(r0 + a, 0, h - 1)
        for b in range(k):
            cols = (c0 + b) % w if wrap_x else np.clip(c0 + b, 0, w - 1)
            out += (wy[..., a] * wx[..., b])[..., None] * img[rows, cols]
    return out, inside


def to_dtype(v, dtype):
    if dtype == "u1":
        return np.clip(np.floor(v + 0.5), 0, 255).astype(np.uint8)
    return v.astype(np.float32)


def erp_rays(w, h, phi_min, phi_max):
    j, i = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    theta = j / w * 2 * np.pi - np.pi
    phi = phi_max - i / h * (phi_max - phi_min)
    return np.stack([np.cos(phi) * np.cos(theta), np.cos(phi) * np.sin(theta), np.sin(phi)], -1)


def erp_coords(d, w, h, phi_min, phi_max):
    theta = np.arctan2(d[..., 1], d[..., 0])
    phi = np.arcsin(np.clip(d[..., 2] / np.linalg.norm(d, axis=-1), -1, 1))
    u = (theta + np.pi) / (2 * np.pi) * w
    v = (phi_max - phi) / (phi_max - phi_min) * h
    return u - 0.5, v - 0.5, (v >= 0) & (v < h)


def orientation(yaw, pitch, roll):
    cy, sy, cp, sp, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(-pitch), np.sin(-pitch), np.cos(roll), np.sin(roll)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def view_rays(pw, ph, hfov, vfov, r):
    j, i = np.meshgrid(np.arange(pw) + 0.5, np.arange(ph) + 0.5)
    a = (2 * j / pw - 1) * np.tan(hfov / 2)
    b = (2 * i / ph - 1) * np.tan(vfov / 2)
    return np.stack([np.ones_like(a), a, -b], -1) @ r.T


# Faces F R B L U D: (yaw, pitch) of their views.
FACES = [(0, 0), (np.pi / 2, 0), (np.pi, 0), (-np.pi / 2, 0), (0, np.pi / 2), (0, -np.pi / 2)]


def make_image(rng, w, h, c, dtype, smooth):
    if dtype == "u1":
        return rng.integers(0, 256, (h, w, c)).astype(np.uint8)
    phase = rng.uniform(0, 2 * np.pi, c)
    if smooth is not None:  # a smooth function of each pixel's ray
        d = smooth
        return (0.5 + 0.2 * np.sin(1.3 * d[..., 0:1] + 0.7 * d[..., 1:2] + phase) +
                0.2 * np.cos(0.9 * d[..., 2:3] - 1.1 * d[..., 1:2] + 2 * phase)).astype(np.float32)
    j, i = np.meshgrid((np.arange(w) + 0.5) / w, (np.arange(h) + 0.5) / h)
    return (0.5 + 0.2 * np.sin(2 * j[..., None] + phase) + 0.2 * np.cos(3 * i[..., None] - phase)).astype(np.float32)


FULL = (-np.pi / 2, np.pi / 2)


def e2c(src, n, mode="bilinear", erp_range=FULL):
    """Six n x n faces of an ERP image [H, W, C] side by side (horizon layout), and comparable."""
    h, w = src.shape[:2]
    outs, oks = [], []
    for yaw, pitch in FACES:
        d = view_rays(n, n, np.pi / 2, np.pi / 2, orientation(yaw, pitch, 0))
        x, y, _ = erp_coords(d, w, h, *erp_range)
        v, inside = sample(src, x, y, mode, True)
        outs.append(v)
        oks.append(inside & tie_free(mode, x, y))
    return np.concatenate(outs, 1), np.concatenate(oks, 1)


def e2p(src, pw, ph, hfov, vfov, yaw, pitch, roll, mode="bilinear", erp_range=FULL):
    h, w = src.shape[:2]
    d = view_rays(pw, ph, hfov, vfov, orientation(yaw, pitch, roll))
    x, y, _ = erp_coords(d, w, h, *erp_range)
    out, inside = sample(src, x, y, mode, True)
    return out, inside & tie_free(mode, x, y)


def rotate(src, yaw, pitch, roll, mode="bilinear"):
    h, w = src.shape[:2]
    d = erp_rays(w, h, *FULL) @ orientation(yaw, pitch, roll)  # rows of Rᵀ d
    x, y, _ = erp_coords(d, w, h, *FULL)
    out, inside = sample(src, x, y, mode, True)
    return out, inside & tie_free(mode, x, y)


def c2e(horizon, ow, oh, mode="bilinear"):
    n = horizon.shape[0]
    faces = [horizon[:, f * n:(f + 1) * n] for f in range(6)]
    d = erp_rays(ow, oh, *FULL)
    m = np.abs(d).argmax(-1)
    ax = np.take_along_axis(d, m[..., None], -1)[..., 0]
    face = np.where(m == 0, np.where(ax > 0, 0, 2), np.where(m == 1, np.where(ax > 0, 1, 3), np.where(ax > 0, 4, 5)))
    out = np.zeros((oh, ow, horizon.shape[2]))
    ok = np.zeros((oh, ow), bool)
    for f, (yaw, pitch) in enumerate(FACES):
        sel = face == f
        cv = d[sel] @ orientation(yaw, pitch, 0)  # view frame: Rᵀ d
        x = (cv[:, 1] / cv[:, 0] + 1) * n / 2 - 0.5
        y = (-cv[:, 2] / cv[:, 0] + 1) * n / 2 - 0.5
        v, inside = sample(faces[f], x, y, mode, False)
        out[sel] = v
        ok[sel] = inside & tie_free(mode, x, y)
    return out, ok


def p2e(img, ow, oh, hfov, vfov, yaw, pitch, roll, mode="bilinear"):
    """ERP image of a perspective view, comparable, and covered."""
    h, w = img.shape[:2]
    cv = erp_rays(ow, oh, *FULL) @ orientation(yaw, pitch, roll)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (cv[..., 1] / cv[..., 0] / np.tan(hfov / 2) + 1) * w / 2
        v = (-cv[..., 2] / cv[..., 0] / np.tan(vfov / 2) + 1) * h / 2
    covered = (cv[..., 0] > 0) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
    with np.errstate(invalid="ignore"):  # a coverage decision within 1e-3 px of the view's edge may go either way
        near_edge = (cv[..., 0] > 0) & (np.abs(np.minimum(np.minimum(u, w - u), np.minimum(v, h - v))) < 1e-3)
    u, v = np.where(covered, u, 0.5), np.where(covered, v, 0.5)
    out, inside = sample(img, u - 0.5, v - 0.5, mode, False)
    out[~covered] = 0
    ok = (inside | ~covered) & tie_free(mode, u - 0.5, v - 0.5) & ~near_edge
    return out, ok, covered


def resample(src, in_range, ow, oh, out_range, mode="bilinear"):
    h, w = src.shape[:2]
    (in_lo, in_hi), (out_lo, out_hi) = in_range, out_range
    in_rad, out_rad = (in_hi - in_lo) / h, (out_hi - out_lo) / oh
    wc, fc, col_ok = axis_weights(w / ow, w / ow / 2, ow, mode, w, True)
    wr, fr, row_ok = axis_weights(out_rad / in_rad, (in_hi - (out_hi - out_rad / 2)) / in_rad, oh, mode, h, False)
    centre = (in_hi - (out_hi - out_rad * (np.arange(oh) + 0.5))) / in_rad
    rows = np.zeros((oh, w, src.shape[2]))
    for t in range(wr.shape[1]):
        rows += wr[:, t, None, None] * src[np.clip(fr + t, 0, h - 1)]
    out = np.zeros((oh, ow, src.shape[2]))
    for t in range(wc.shape[1]):
        out += wc[None, :, t, None] * rows[:, (fc + t) % w]
    row_in = (centre >= 0) & (centre < h)
    out[~row_in] = 0
    return out, (row_ok | ~row_in)[:, None] & col_ok[None, :]


def main():
    op = sys.argv[1]
    a = dict(kv.split("=") for kv in sys.argv[2:])
    num = lambda k: float(a[k])
    w, h, c = int(a["w"]), int(a["h"]), int(a["c"])
    dtype, mode = a.get("dtype", "u1"), a.get("mode", "bilinear")
    rng = np.random.default_rng(int(a.get("seed", 0)))
    ypr = lambda: (num("yaw"), num("pitch"), num("roll"))
    if op in ("e2c", "e2p", "rotate", "resample"):
        erp_range = (num("in_min"), num("in_max")) if op == "resample" else FULL
        img = make_image(rng, w, h, c, dtype, erp_rays(w, h, *erp_range))
        src = img.astype(np.float64)
    if op == "e2c":
        out, ok = e2c(src, int(a["face"]), mode)
    elif op == "e2p":
        out, ok = e2p(src, int(a["pw"]), int(a["ph"]), num("hfov"), num("vfov"), *ypr(), mode)
    elif op == "rotate":
        out, ok = rotate(src, *ypr(), mode)
    elif op == "c2e":
        assert w == 6 * h
        img = np.concatenate([make_image(rng, h, h, c, dtype, None) for _ in FACES], 1)
        out, ok = c2e(img.astype(np.float64), int(a["ow"]), int(a["oh"]), mode)
    elif op == "p2e":
        img = make_image(rng, w, h, c, dtype, None)
        out, ok, covered = p2e(img.astype(np.float64), int(a["ow"]), int(a["oh"]), num("hfov"), num("vfov"), *ypr(),
                               mode)
        emit("covered", covered)
    elif op == "resample":
        out, ok = resample(src, erp_range, int(a["ow"]), int(a["oh"]), (num("out_min"), num("out_max")), mode)
    else:
        raise SystemExit("unknown op " + op)
    emit("input", img)
    emit("output", to_dtype(out, dtype))
    emit("comparable", ok)
    end()


def axis_weights(step, centre0, n, mode, size, wrap):
    """Per output index: weights [n, k] over input indices first + t; ok where no tap was clamped."""
    centres = centre0 + step * np.arange(n)
    if step > 1 and mode != "nearest":
        lo, hi = centres - step / 2, centres + step / 2
        first = np.floor(lo).astype(np.int64)
        k = int(np.ceil(step)) + 1
        idx = first[:, None] + np.arange(k)[None, :]
        weights = np.clip(np.minimum(hi[:, None], idx + 1) - np.maximum(lo[:, None], idx), 0, None) / step
        last = np.ceil(hi).astype(np.int64)
    else:
        first, weights = kernel(mode, centres - 0.5)
        last = first + weights.shape[1]
        if mode == "nearest":
            ok_tie = tie_free(mode, centres - 0.5, centres - 0.5)
    ok = np.ones(n, bool) if wrap else (first >= 0) & (last <= size)
    if mode == "nearest":
        ok &= ok_tie
    return weights, first, ok


if __name__ == "__main__":
    main()
