"""RosNode helpers: the GIL switch interval of the `h2r ros` processes."""

import sys

import pytest

from h2r_bt.errors import H2RError
from h2r_bt.ros2.node import gil_switch_interval


def test_gil_switch_interval_is_set_for_the_block_and_restored(cfg):
    before = sys.getswitchinterval()
    with gil_switch_interval(cfg):
        assert sys.getswitchinterval() == pytest.approx(cfg["gil_switch_interval_s"])
        assert cfg["gil_switch_interval_s"] < before  # shorter than Python's default
    assert sys.getswitchinterval() == before
    with pytest.raises(RuntimeError), gil_switch_interval(cfg):
        raise RuntimeError("the block failed")
    assert sys.getswitchinterval() == before


def test_gil_switch_interval_rejects_a_bad_value(cfg):
    cfg["gil_switch_interval_s"] = 0.0
    with pytest.raises(H2RError, match="gil_switch_interval_s"):
        with gil_switch_interval(cfg):
            pass
