"""Scenes and overrides by field path: no daemon needed."""

import json
import os
import tempfile
import unittest

import harness
import segfill_client as sf

DEMO = os.path.join(harness.SOURCE_DIR, "scenes", "demo-glass-beads.json")


class OverrideTest(unittest.TestCase):
    def test_paths(self):
        base = sf.load_scene(DEMO)
        s = sf.apply_overrides(base, {"materials[0].alpha": 4e-5, "chute.feed_velocity": 0.3,
                                      "numerics.end.max_time": 2.0,
                                      "chute.size_distribution.d_max": 0.018,
                                      "materials[-1].density": 1200})
        self.assertEqual(s["materials"][0]["alpha"], 4e-5)
        self.assertEqual(s["chute"]["feed_velocity"], 0.3)
        self.assertEqual(s["numerics"]["end"], {"max_time": 2.0})  # created
        self.assertEqual(s["chute"]["size_distribution"]["d_max"], 0.018)
        self.assertEqual(s["materials"][1]["density"], 1200)
        # the base is untouched
        self.assertEqual(base["materials"][0]["alpha"], 4e-6)
        self.assertNotIn("end", base["numerics"])
        self.assertEqual(sf.get_path(s, "materials[0].alpha"), 4e-5)
        self.assertIsNone(sf.get_path(s, "materials[7].alpha"))

    def test_camel_case_keys_are_reused(self):
        s = sf.apply_overrides({"chute": {"feedVelocity": 1.0}}, {"chute.feed_velocity": 0.2})
        self.assertEqual(s, {"chute": {"feedVelocity": 0.2}})

    def test_bad_paths(self):
        base = sf.load_scene(DEMO)
        for path in ("materials[5].alpha", "chute.feed_velocity.x", "materials.alpha", "a..b",
                     "materials[x]", ""):
            with self.subTest(path=path), self.assertRaises(sf.SceneError):
                sf.apply_overrides(base, {path: 1})

    def test_to_proto_names_unknown_fields(self):
        s = sf.apply_overrides(sf.load_scene(DEMO), {"chute.feed_speed": 1.0})
        with self.assertRaisesRegex(sf.SceneError, "feed_speed"):
            sf.to_proto(s)
        p = sf.to_proto(sf.apply_overrides(sf.load_scene(DEMO), {"materials[0].alpha": 4e-5}))
        self.assertAlmostEqual(p.materials[0].alpha, 4e-5)

    def test_load_forms(self):
        d = sf.load_scene(DEMO)
        self.assertEqual(sf.load_scene(json.dumps(d)), d)
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(d, f)
        try:
            self.assertEqual(sf.load_scene(f.name), d)
        finally:
            os.remove(f.name)
        with self.assertRaises(sf.SceneError):
            sf.load_scene("/nonexistent/scene.json")

    def test_table(self):
        t = sf.format_table([{"a": 1, "b": 2.5e-6, "c": None}], [("A", "a"), ("B", "b"), ("C", "c")])
        self.assertIn("2.500e-06", t)
        self.assertEqual(t.splitlines()[2].split()[-1], "-")


if __name__ == "__main__":
    unittest.main()
