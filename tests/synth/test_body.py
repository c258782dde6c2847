import numpy as np
import pytest

from deixis.synth import PointingArm, build_person
from deixis.synth.body import PersonModel


def _person() -> PersonModel:
    arm = PointingArm(direction=np.array([1.0, 0.0, 0.0]))
    return build_person(0, np.zeros(2), 0.0, {"right": arm}, rng=np.random.default_rng(0))


def test_pointing_arm_gives_knuckle_tip_and_finger_direction():
    model = _person()
    mcp, tip, direction = model.arms["right"].pointing()
    np.testing.assert_array_equal(mcp, model.keypoints["right_index_mcp"])
    np.testing.assert_array_equal(tip, model.keypoints["right_index_tip"])
    np.testing.assert_allclose(direction, (tip - mcp) / np.linalg.norm(tip - mcp), atol=1e-12)
    # the finger roughly follows the requested direction (a straight one-finger point)
    assert float(direction @ np.array([1.0, 0.0, 0.0])) > 0.9
    # an index finger is a few centimetres long
    assert 0.03 < float(np.linalg.norm(tip - mcp)) < 0.15


def test_relaxed_arm_has_no_pointing_geometry():
    model = _person()
    assert model.arms["left"].mcp is None
    with pytest.raises(ValueError, match="the arm is not pointing"):
        model.arms["left"].pointing()
