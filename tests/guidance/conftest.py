import numpy as np
import pytest

from harness import frames
from harness.plugins import EpisodeContext
from harness.seeding import Streams
from harness.types import CameraModel


@pytest.fixture
def ctx():
    K = frames.intrinsics(640, 480, np.radians(60))
    cam = CameraModel(640, 480, K, frames.R_BC_DOWN, np.zeros(3))
    return EpisodeContext(site=None, camera=cam, pad_size_m=(1.2, 1.0), control_dt_s=0.05,
                          streams=Streams.from_seed(1), cg_height_m=0.1)
