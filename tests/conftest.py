import numpy as np
import pytest

from heavylift.core.model import RobotModel


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    return RobotModel()


def random_poses(robot: RobotModel, n: int, seed: int = 0, shrink: float = 0.15) -> np.ndarray:
    """n joint vectors drawn inside the joint ranges, kept ``shrink`` of the range off each limit."""
    lo, hi = robot.joint_range.T
    pad = shrink * (hi - lo)
    return np.random.default_rng(seed).uniform(lo + pad, hi - pad, size=(n, len(lo)))
