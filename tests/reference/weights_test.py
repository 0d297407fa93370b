"""safetensors: bit-exact round trip, the writer's layout, hostile files, and the model loader's checks."""
import json
import os
import struct
import tempfile
import unittest

import numpy as np
import torch

import support
from sphereocc_ref import config as cfg
from sphereocc_ref import init, store, weights
from sphereocc_ref.model import SphereOcc


def raw_file(path, header, data=b"", pad=True):
    text = json.dumps(header).encode() if not isinstance(header, bytes) else header
    if pad:
        text += b" " * (-len(text) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)) + text + data)


class RoundTrip(support.TempDirCase):
    def setUp(self):
        super().setUp()
        self.path = os.path.join(self.dir.name, "w.safetensors")

    def test_bit_exact(self):
        g = torch.Generator().manual_seed(support.SEED)
        tensors = {"b.weight": torch.randn(3, 4, 5, generator=g), "a": torch.randn(7, generator=g),
                   "special": torch.tensor([np.nan, np.inf, -np.inf, -0.0, 1e-45, 3.4e38]),
                   "empty": torch.zeros(0, 3), "scalar": torch.tensor(2.5)}
        weights.write(self.path, tensors, {"k": "v"})
        back, meta = weights.read(self.path)
        self.assertEqual(meta, {"k": "v"})
        self.assertEqual(sorted(back), sorted(tensors))
        for k, v in tensors.items():
            self.assertEqual(back[k].dtype, torch.float32)
            self.assertEqual(back[k].shape, v.shape, k)
            self.assertEqual(back[k].numpy().tobytes(), v.numpy().tobytes(), k)

    def test_layout(self):
        weights.write(self.path, {"z": torch.ones(3), "a": torch.ones(2, 2)}, {"m": "1"})
        with open(self.path, "rb") as f:
            n = struct.unpack("<Q", f.read(8))[0]
            text = f.read(n).decode()
        self.assertEqual(n % 8, 0)
        header = json.loads(text)
        self.assertEqual(list(header), ["__metadata__", "a", "z"])
        self.assertEqual(header["a"], {"dtype": "F32", "shape": [2, 2], "data_offsets": [0, 16]})
        self.assertEqual(header["z"]["data_offsets"], [16, 28])

    def test_model_round_trip(self):
        m = SphereOcc(cfg.tiny())
        init.initialise(m, support.SEED)
        store.save(self.path, m)
        back = store.load(self.path)
        self.assertEqual(back.config, m.config)
        self.assertEqual(back.provenance, f"untrained: seeded initialisation (seed {support.SEED})")
        for k, v in m.state_dict().items():
            self.assertTrue(torch.equal(v, back.state_dict()[k]), k)


class HostileFiles(support.TempDirCase):
    def setUp(self):
        super().setUp()
        self.path = os.path.join(self.dir.name, "bad.safetensors")

    def expect(self, word):
        with self.assertRaises(weights.WeightsError) as e:
            weights.read(self.path)
        message = str(e.exception)
        self.assertIn("bad.safetensors", message)
        self.assertIn(word, message)

    def entry(self, shape, begin, end, dtype="F32"):
        return {"dtype": dtype, "shape": shape, "data_offsets": [begin, end]}

    def test_short_file(self):
        with open(self.path, "wb") as f:
            f.write(b"\x01\x00")
        self.expect("shorter than")

    def test_header_beyond_file(self):
        with open(self.path, "wb") as f:
            f.write(struct.pack("<Q", 1000) + b"{}")
        self.expect("exceeds the file")

    def test_huge_header_length(self):
        with open(self.path, "wb") as f:
            f.write(struct.pack("<Q", 1 << 62) + b"{}")
        self.expect("exceeds the limit")

    def test_not_json(self):
        raw_file(self.path, b"{not json")
        self.expect("not valid JSON")

    def test_duplicate_keys(self):
        raw_file(self.path, b'{"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},'
                            b'"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}}', b"\0" * 4)
        self.expect("duplicate key")

    def test_not_an_object(self):
        raw_file(self.path, [1, 2])
        self.expect("not a JSON object")

    def test_bad_entries(self):
        cases = [({"a": 5}, "not an object"), ({"a": self.entry([1], 0, 4, "F8_E5M2")}, "unsupported dtype"),
                 ({"a": self.entry([-1], 0, 4)}, "shape"), ({"a": self.entry([1.5], 0, 4)}, "shape"),
                 ({"a": self.entry([1], 4, 0)}, "data_offsets"), ({"a": self.entry([2], 0, 4)}, "do not hold"),
                 ({"a": self.entry([1], 0, 4), "__metadata__": {"k": 1}}, "__metadata__")]
        for header, word in cases:
            raw_file(self.path, header, b"\0" * 8)
            self.expect(word)

    def test_gaps_overlaps_and_trailing_bytes(self):
        raw_file(self.path, {"a": self.entry([1], 0, 4), "b": self.entry([1], 8, 12)}, b"\0" * 12)
        self.expect("gap or overlap")
        raw_file(self.path, {"a": self.entry([2], 0, 8), "b": self.entry([1], 4, 8)}, b"\0" * 8)
        self.expect("gap or overlap")
        raw_file(self.path, {"a": self.entry([1], 0, 4)}, b"\0" * 8)
        self.expect("cover 4 bytes of a 8-byte")
        raw_file(self.path, {"a": self.entry([4], 0, 16)}, b"\0" * 8)
        self.expect("cover 16 bytes of a 8-byte")

    def test_missing_file(self):
        with self.assertRaises(weights.WeightsError) as e:
            weights.read(os.path.join(self.dir.name, "nothing.safetensors"))
        self.assertIn("nothing.safetensors", str(e.exception))


class ModelLoader(unittest.TestCase):
    def test_missing_unexpected_and_misshaped_tensors_are_named(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "w.safetensors")
            m = SphereOcc(cfg.tiny())
            state = dict(m.state_dict())
            del state["pts_bbox_head.occ.3.weight"]
            state["pts_bbox_head.extra"] = torch.zeros(2)
            state["img_neck.fpn_convs.0.conv.bias"] = torch.zeros(3)
            weights.write(path, state, {"sphereocc_config": m.config.to_json()})
            with self.assertRaises(ValueError) as e:
                store.load(path)
            message = str(e.exception)
            for word in ("w.safetensors", "missing tensor 'pts_bbox_head.occ.3.weight'",
                         "unexpected tensor 'pts_bbox_head.extra'", "'img_neck.fpn_convs.0.conv.bias' has shape [3]"):
                self.assertIn(word, message)
            weights.write(path, m.state_dict())
            with self.assertRaises(ValueError) as e:
                store.load(path)
            self.assertIn("no sphereocc_config", str(e.exception))


if __name__ == "__main__":
    support.main()
