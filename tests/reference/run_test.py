"""The command line end to end: weights, dumps and manifest, the oracle wire format, errors, the count report."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import support

RUN = os.path.join(support.ROOT, "tools", "reference", "sphereocc_ref", "run.py")
BLOCKS = (["image", "input", "backbone.c3", "backbone.c4", "backbone.c5", "fpn.p0", "fpn.p1", "fpn.p2"]
          + [f"transfer.v{l}" for l in range(3)]
          + [f"{b}.{l}" for l in range(3) for b in ("reference_points", "visible", "lifting", "csrr", "csrr_gate", "ser")]
          + [f"decoder.{i}" for i in range(7)] + [f"logits.{s}" for s in range(4)] + ["labels"])


def run(*args):
    return subprocess.run([sys.executable, RUN, *args], capture_output=True)


def parse_wire(data):
    """tests/support/python_oracle.hpp's format: 'array name dtype ndim dims...\\n' + bytes, then 'end\\n'."""
    out, pos = {}, 0
    sizes = {"f4": "<f4", "f8": "<f8", "i4": "<i4", "i8": "<i8", "u1": "u1"}
    while True:
        eol = data.index(b"\n", pos)
        words = data[pos:eol].decode().split()
        pos = eol + 1
        if words == ["end"]:
            assert pos == len(data), "bytes after end"
            return out
        _, name, code, ndim, *dims = words
        shape = tuple(int(d) for d in dims)
        assert len(shape) == int(ndim)
        n = int(np.prod(shape, dtype=np.int64)) * np.dtype(sizes[code]).itemsize
        out[name] = np.frombuffer(data[pos:pos + n], dtype=sizes[code]).reshape(shape)
        pos += n


class CommandLine(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        d = cls.dir.name
        cls.weights, cls.image, cls.dump = (os.path.join(d, "w.safetensors"), os.path.join(d, "pano.ppm"),
                                            os.path.join(d, "dump"))
        cls.first = run("--config", "tiny", "--seed", str(support.SEED), "--write-weights", cls.weights,
                        "--synthetic-image", "--write-image", cls.image, "--dump", cls.dump, "--dump-blocks")

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def test_dump_and_manifest(self):
        self.assertEqual(self.first.returncode, 0, self.first.stderr.decode())
        with open(os.path.join(self.dump, "manifest.json")) as f:
            manifest = json.load(f)
        self.assertEqual(sorted(manifest["tensors"]), sorted(BLOCKS))
        self.assertEqual(manifest["config"]["depth"], 50)
        for name, entry in manifest["tensors"].items():
            array = np.load(os.path.join(self.dump, entry["file"]))
            self.assertEqual(list(array.shape), entry["shape"], name)
            self.assertEqual(str(array.dtype), entry["dtype"], name)
            self.assertTrue(entry["layout"], name)
        self.assertEqual(manifest["tensors"]["lifting.0"]["shape"], [16, 20, 20, 4])
        self.assertEqual(manifest["tensors"]["labels"]["dtype"], "uint8")

    def test_weights_and_image_files_reproduce_the_dump(self):
        again = os.path.join(self.dir.name, "again")
        r = run("--weights", self.weights, "--image", self.image, "--dump", again)
        self.assertEqual(r.returncode, 0, r.stderr.decode())
        self.assertEqual(sorted(os.listdir(again)), sorted(["image.npy", "input.npy", "labels.npy", "manifest.json"]
                                                           + [f"logits.{s}.npy" for s in range(4)]))
        for s in range(4):
            np.testing.assert_array_equal(np.load(os.path.join(again, f"logits.{s}.npy")),
                                          np.load(os.path.join(self.dump, f"logits.{s}.npy")))

    def test_emit_wire_format(self):
        r = run("--weights", self.weights, "--image", self.image, "--emit")
        self.assertEqual(r.returncode, 0, r.stderr.decode())
        arrays = parse_wire(r.stdout)
        self.assertEqual(sorted(arrays), sorted(BLOCKS))
        for name in ("ser.2", "logits.3", "visible.0", "reference_points.1"):
            dumped = np.load(os.path.join(self.dump, name + ".npy"))
            np.testing.assert_array_equal(arrays[name], dumped.astype(arrays[name].dtype), err_msg=name)

    def test_chosen_blocks(self):
        r = run("--weights", self.weights, "--image", self.image, "--emit", "--blocks", "ser.1,logits.0")
        self.assertEqual(r.returncode, 0, r.stderr.decode())
        self.assertEqual(sorted(parse_wire(r.stdout)), ["image", "input", "logits.0", "ser.1"])

    def test_errors_name_the_file(self):
        wrong = os.path.join(self.dir.name, "wrong.ppm")
        with open(wrong, "wb") as f:
            f.write(b"P6\n64 32\n255\n" + bytes(64 * 32 * 3))
        r = run("--weights", self.weights, "--image", wrong, "--dump", os.path.join(self.dir.name, "x"))
        self.assertEqual(r.returncode, 1)
        self.assertIn(b"wrong.ppm: image is 64x32, the model takes 256x64", r.stderr)
        r = run("--weights", os.path.join(self.dir.name, "none.safetensors"), "--synthetic-image", "--emit")
        self.assertEqual(r.returncode, 1)
        self.assertIn(b"none.safetensors", r.stderr)

    def test_count_report(self):
        r = run("--config", "full", "--count-params")
        self.assertEqual(r.returncode, 0, r.stderr.decode())
        text = r.stdout.decode()
        self.assertIn("90,069,582", text)
        self.assertIn("+1,283", text)
        self.assertIn("+326,480", text)


if __name__ == "__main__":
    support.main()
