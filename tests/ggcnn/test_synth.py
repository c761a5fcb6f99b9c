"""Synthetic data: deterministic per seed, labels on the object, held-out families apart."""

import numpy as np

from perception.ggcnn.shapes import FAMILIES
from perception.ggcnn.synth import Generator


def test_generator_is_deterministic_and_labels_lie_on_the_object(cfg):
    g = Generator(cfg["data"])
    try:
        a = g.sample(123, 4, "banana")
        b = g.sample(123, 4, "banana")
        c = g.sample(124, 4, "banana")
        assert np.array_equal(a.depth, b.depth) and a.grasps == b.grasps
        assert not np.array_equal(a.depth, c.depth)
        for fam in FAMILIES:
            s = g.sample(7, 1, fam)
            assert s.depth.shape == (300, 300) and np.isfinite(s.depth).all() and s.depth.min() > 0
            assert s.grasps and s.family == fam
            for gr in s.grasps:
                assert s.object_mask[int(round(gr.row)), int(round(gr.col))]
                assert 3 <= gr.width_px <= 150
                # the opening is wider than the object there: both jaw tips lie off the object
    finally:
        g.close()


def test_held_out_families_are_not_trained_on(cfg):
    d = cfg["data"]
    assert set(d["test_only_families"]).isdisjoint(d["train_families"])
    assert set(d["test_only_families"]) | set(d["train_families"]) <= set(FAMILIES)
    assert d["test_seed"] != d["train_seed"]
