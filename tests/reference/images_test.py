"""Image readers (PNG, PPM, NPY) on good and hostile files; the synthetic panorama; caffe normalisation."""
import os
import struct
import unittest
import zlib

import numpy as np
import torch

import support
from sphereocc_ref import config as cfg
from sphereocc_ref import images


def png_bytes(image, colour=2, depth=8, width=None, height=None, corrupt=False):
    h, w, _ = image.shape
    raw = b"".join(b"\x00" + image[r].tobytes() for r in range(h))
    data = zlib.compress(raw)
    if corrupt:
        data = data[: len(data) // 2]

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    ihdr = struct.pack(">IIBBBBB", width or w, height or h, depth, colour, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", data) + chunk(b"IEND", b"")


class Readers(support.TempDirCase):
    def setUp(self):
        super().setUp()
        self.image = np.random.default_rng(support.SEED).integers(0, 256, (5, 7, 3), dtype=np.uint8)

    def path(self, name, data=None):
        p = os.path.join(self.dir.name, name)
        if data is not None:
            with open(p, "wb") as f:
                f.write(data)
        return p

    def expect(self, path, word):
        with self.assertRaises(images.ImageError) as e:
            images.read_image(path)
        self.assertIn(os.path.basename(path), str(e.exception))
        self.assertIn(word, str(e.exception))

    def test_round_trips(self):
        p = self.path("a.ppm")
        images.write_ppm(p, self.image)
        np.testing.assert_array_equal(images.read_image(p), self.image)
        np.testing.assert_array_equal(images.read_image(self.path("a.png", png_bytes(self.image))), self.image)
        np.save(self.path("a.npy"), self.image)
        np.testing.assert_array_equal(images.read_image(self.path("a.npy")), self.image)

    def test_ppm_with_comment(self):
        data = b"P6\n# made by hand\n7 5\n255\n" + self.image.tobytes()
        np.testing.assert_array_equal(images.read_image(self.path("c.ppm", data)), self.image)

    def test_hostile_ppm(self):
        self.expect(self.path("a.ppm", b"P5\n7 5\n255\n" + bytes(35)), "not a binary PPM")
        self.expect(self.path("b.ppm", b"P6\n7 5\n255\n" + bytes(10)), "pixel bytes")
        self.expect(self.path("c.ppm", b"P6\n7 5\n65535\n" + bytes(210)), "maxval")
        self.expect(self.path("d.ppm", b"P6\n99999 99999\n255\n"), "outside")
        self.expect(self.path("e.ppm", b"P6\n7"), "malformed")
        self.expect(self.path("f.ppm", b"P6\n1234567890123 5\n255\n"), "malformed")

    def test_hostile_png(self):
        self.expect(self.path("a.png", b"\x89PNG\r\n\x1a\nshort"), "not a PNG")
        self.expect(self.path("b.png", png_bytes(self.image, colour=0)), "8-bit RGB")
        self.expect(self.path("c.png", png_bytes(self.image, depth=16)), "8-bit RGB")
        self.expect(self.path("d.png", png_bytes(self.image, width=100000)), "outside")
        self.expect(self.path("e.png", png_bytes(self.image, corrupt=True)), "corrupt PNG")

    def test_hostile_npy_and_names(self):
        np.save(self.path("f.npy"), self.image.astype(np.float32))
        self.expect(self.path("f.npy"), "uint8 (H, W, 3)")
        self.expect(self.path("g.npy", b"\x93NUMPY garbage"), "not a readable")
        self.expect(self.path("h.jpg", b""), "unknown image extension")
        self.expect(os.path.join(self.dir.name, "missing.png"), "cannot read")


class Synthetic(unittest.TestCase):
    def test_seeded_and_periodic(self):
        a = images.synthetic_image(256, 64, support.SEED)
        self.assertEqual(a.shape, (64, 256, 3))
        self.assertEqual(a.dtype, np.uint8)
        np.testing.assert_array_equal(a, images.synthetic_image(256, 64, support.SEED))
        self.assertFalse(np.array_equal(a, images.synthetic_image(256, 64, support.SEED + 1)))
        seam = np.abs(a[:, 0].astype(int) - a[:, -1].astype(int)).mean()
        inner = np.abs(a[:, 100].astype(int) - a[:, 101].astype(int)).mean()
        self.assertLess(seam, 2 * inner + 5)

    def test_bad_size(self):
        for w, h in ((0, 64), (256, -1), (images.MAX_SIDE + 1, 1)):
            with self.assertRaises(images.ImageError):
                images.synthetic_image(w, h, support.SEED)

    def test_normalise_is_caffe_bgr_for_resnet(self):
        image = np.zeros((2, 3, 3), dtype=np.uint8)
        image[..., 0], image[..., 1], image[..., 2] = 10, 20, 30  # R, G, B
        x = images.normalise(image, cfg.baseline())
        self.assertEqual(tuple(x.shape), (1, 3, 2, 3))
        expect = torch.tensor([30 - 103.530, 20 - 116.280, 10 - 123.675], dtype=torch.float32)
        self.assertTrue(torch.equal(x[0, :, 1, 2], expect))

    def test_normalise_is_imagenet_rgb_for_internimage(self):
        image = np.zeros((2, 3, 3), dtype=np.uint8)
        image[..., 0], image[..., 1], image[..., 2] = 10, 20, 255  # R, G, B
        x = images.normalise(image, cfg.sphereocc())
        expect = np.array([(10 - 123.675) / 58.395, (20 - 116.28) / 57.12, (255 - 103.53) / 57.375])
        np.testing.assert_allclose(x[0, :, 1, 2].numpy(), expect, rtol=1e-6)


if __name__ == "__main__":
    support.main()
