"""Configuration: presets, JSON round trip, and the errors of invalid knobs."""
import dataclasses
import os
import tempfile
import unittest

import support
from sphereocc_ref import config as cfg


class Config(unittest.TestCase):
    def test_presets_validate(self):
        for name in cfg.PRESETS:
            cfg.load(name).validate()

    def test_json_round_trip(self):
        for name in cfg.PRESETS:
            base = cfg.load(name)
            c = dataclasses.replace(base, content_size=(base.image_width - 16, base.image_height))
            self.assertEqual(cfg.Config.from_json(c.to_json()), c)

    def test_tiny_has_every_block(self):
        c = cfg.tiny()
        self.assertTrue(c.csrr and c.ser and any(c.stage_with_dcn))
        self.assertEqual(c.output_size(), (40, 40, 8))

    def test_invalid_knobs_name_themselves(self):
        cases = {"depth": dict(depth=152), "DCN": dict(depth=18), "multiples of 32": dict(image_width=250),
                 "csrr_regions[2]": dict(csrr_regions=((5, 5, 2),) * 3), "padding": dict(padding="reflect"),
                 "ser_descriptor": dict(ser_descriptor="rho"), "wrap_x": dict(content_size=(200, 64),
                                                                               padding="wrap_x"),
                 "embed_dims[0]": dict(embed_dims=(12, 32, 64)),
                 "finite": dict(point_cloud_range=(-float("inf"), -20.0, -5.0, 20.0, 20.0, 3.0)),
                 "phi_min": dict(phi_min=float("nan")), "grid level 1": dict(
                     grid_levels=((20, 20, 4), (10, 8, 2), (5, 5, 1)))}
        for word, change in cases.items():
            with self.assertRaises(ValueError) as e:
                dataclasses.replace(cfg.tiny(), **change).validate()
            self.assertIn(word, str(e.exception))

    def test_bad_files(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "c.json")
            for text, word in (('{"depth": 50, "colour": 1}', "unknown keys"), ("[1]", "object"),
                               ('{"depth": 7}', "depth"), ("{", "c.json")):
                with open(path, "w") as f:
                    f.write(text)
                with self.assertRaises(ValueError) as e:
                    cfg.load(path)
                self.assertIn(word, str(e.exception))
            with self.assertRaises(ValueError) as e:
                cfg.load(os.path.join(d, "missing.json"))
            self.assertIn("missing.json", str(e.exception))


if __name__ == "__main__":
    support.main()
