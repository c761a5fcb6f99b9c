"""Shared fixtures for the control tests: the robot config and one Kinematics per session."""

import pytest

from control.kinematics import Kinematics
from h2r_bt.config import load_config


@pytest.fixture(scope="session")
def cfg():
    return load_config("robot")


@pytest.fixture(scope="session")
def kin(cfg):
    return Kinematics.from_config(cfg)
