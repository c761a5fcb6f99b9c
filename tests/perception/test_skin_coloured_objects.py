"""Skin-coloured and brown/red objects are not people (the side-left/side-right regression).

The old skin model was an ellipse in YCrCb's Cr/Cb plane; Cr/Cb scale with brightness, so the
custard box's brown (0.55, 0.35, 0.20) — and its shaded faces — landed on bright skin and half the
box became "hand": the grasp's fingers (and the tree's 3-D gripper check) met phantom human
pixels on the object itself. In log-chromaticity (log R/G, log B/G) shading cancels and the box is
many sigmas from skin. These tests fail on the old model and keep the safety figure: every truth
human pixel near the object is still found.
"""

import numpy as np
import pytest

from h2r_bt.clock import ManualClock
from h2r_bt.ports import TruthLabel
from perception.build import build_pipeline, load_perception_config
from perception.evaluate import grasp_clearance_px, human_scores, object_scores
from perception.segmentation import LogChromaModel, log_chroma

import sim_frames
from painted import OBJECT, SKIN, scene

CUSTARD = (140, 89, 51)  # sim/objects.yaml custard rgba 0.55/0.35/0.20 in 8 bit


@pytest.fixture(scope="module")
def pipe():
    return build_pipeline(load_perception_config(), clock=ManualClock(), mode="lockstep")


def _hand_cfg():
    return load_perception_config()["segmentation"]["hand"]


def test_shading_does_not_move_log_chromaticity():
    rgb = np.array([[[200, 128, 64], [100, 64, 32], [50, 32, 16]]], np.uint8)
    lrg, lbg = log_chroma(rgb)
    assert np.allclose(lrg, lrg[0, 0], atol=0.03) and np.allclose(lbg, lbg[0, 0], atol=0.05)


@pytest.mark.parametrize("shade", [1.0, 0.7, 0.45])
def test_skin_is_skin_and_brown_is_not_at_any_shade(shade):
    model = LogChromaModel(_hand_cfg()["skin"])
    strong = float(_hand_cfg()["strong_sigma"]) ** 2
    skin = (np.array(SKIN) * shade).astype(np.uint8)[None, None]
    brown = (np.array(CUSTARD) * shade).astype(np.uint8)[None, None]
    assert model.distance2(skin)[0, 0] <= strong
    assert model.distance2(brown)[0, 0] > 25 * strong  # five times the seed radius away


def test_a_brown_box_in_a_hand_is_the_object_not_the_hand(pipe):
    """Painted: the same hand holding a green and a brown box. Old model: the brown box was
    100 % hand (no target, no grasp); now both lose only the safety margin along the fingers."""
    lost = {}
    for colour in (OBJECT, CUSTARD):
        frame = scene(obj_colour=colour)
        snap = pipe.process(frame)
        obj = frame.truth == int(TruthLabel.OBJECT)
        lost[colour] = (snap.hand_mask & obj).sum() / obj.sum()
        assert human_scores(snap.human_mask, frame)["near_recall"] == 1.0
        assert snap.target is not None and object_scores(snap.target.mask, frame)["iou"] > 0.6
        assert snap.grasp is not None and grasp_clearance_px(snap.grasp.pixel, frame) > 5.0
    assert lost[CUSTARD] <= lost[OBJECT] + 0.01 and lost[CUSTARD] < 0.3, lost


@pytest.mark.parametrize("name,overrides", [("side-left", ()), ("side-right", ()),
                                            ("static-pinch", ("object=peach",)),
                                            ("static-pinch", ("object=custard",))])
def test_skin_coloured_object_presented_is_not_labelled_human(pipe, name, overrides):
    frame = sim_frames.frames(name, overrides)[0]
    snap = pipe.process(frame)
    obj = frame.truth == int(TruthLabel.OBJECT)
    # Old model: 51-55 % of the custard box / peach labelled hand; now the margin band only.
    assert (snap.human_mask & obj).sum() < 0.25 * obj.sum(), (name, overrides)
    assert human_scores(snap.human_mask, frame)["near_recall"] == 1.0
    assert snap.target is not None, snap.reason
    assert object_scores(snap.target.mask, frame)["iou"] > 0.6  # old: 0.36-0.40
    g = snap.grasp
    assert g is not None, snap.reason
    assert grasp_clearance_px(g.pixel, frame) > 5.0


def test_side_left_custard_grasp_fingers_clear_of_the_hand(pipe):
    """The old model's phantom hand on the box left no candidate whose fingers were clear."""
    snap = pipe.process(sim_frames.one("side-left"))
    assert snap.grasp is not None and snap.grasp.fingers_clear


def test_calibration_statistics_are_robust_to_outliers():
    """calibrate_skin: median / MAD sigma / inlier correlation; a sleeve's pixels (10 %) do not
    drag the skin ellipse."""
    from perception.calibrate_skin import robust_stats

    rng = np.random.default_rng(0)
    cov = [[0.12 ** 2, -0.3 * 0.12 * 0.02], [-0.3 * 0.12 * 0.02, 0.02 ** 2]]
    skin = rng.multivariate_normal([0.16, -0.21], cov, 20000)
    sleeve = rng.normal([-0.8, 0.3], 0.05, (2000, 2))
    s = robust_stats(np.concatenate([skin, sleeve]))
    assert abs(s["log_rg_mean"] - 0.16) < 0.02 and abs(s["log_bg_mean"] + 0.21) < 0.005
    assert 0.10 < s["log_rg_sigma"] < 0.15 and 0.017 < s["log_bg_sigma"] < 0.025
    assert -0.45 < s["corr"] < -0.15 and s["pixels"] == 22000
