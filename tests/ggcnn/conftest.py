"""Shared fixtures: the GG-CNN config and small deterministic weights for API tests."""

import pytest
import torch

from h2r_bt.config import load_config
from perception.ggcnn.model import build
from perception.ggcnn.weights import save


@pytest.fixture(scope="session")
def cfg():
    return load_config("ggcnn")


@pytest.fixture(scope="session")
def seeded_weights(tmp_path_factory):
    """A seeded (untrained) GG-CNN in our format: exercises loading, backends and I/O paths."""
    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("w") / "seeded.pt"
    save(build("ggcnn"), path, "ggcnn", {"note": "test"})
    return path
