"""Ground-truth records of a rendered scene."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from deixis.frame import Box, RGBDFrame

if TYPE_CHECKING:
    from deixis.synth.sampling import SceneSpec

__all__ = ["HandTruth", "PersonTruth", "SynthSample", "SynthTruth"]


@dataclass(frozen=True, eq=False)
class HandTruth:
    """Ground truth of one pointing hand (camera frame unless named ``_world``).

    Attributes:
        person: the person's id.
        arm: ``"left"`` or ``"right"``.
        form: ``"one_finger"`` or ``"flat"``.
        direction: (3,) unit finger direction (index MCP to tip chord), camera frame.
        direction_world: the same in the world frame.
        hand_point: (3,) a point on the rendered hand surface near the finger.
        fingertip, mcp: (3,) index fingertip and knuckle.
        hand_box: the pointing hand's pixel box (visible pixels, 10% margin), or None when the
            hand is not visible.
        visible_pixels: how many pixels of the hand are visible.
        distance_m: distance of the hand centre from the camera.
        band: ``close``, ``far``, ``distant`` or ``out``.
        angle_to_los_deg: angle between the finger axis and the line of sight from the camera
            to the hand (0: pointing straight at or away from the camera), degrees.
        factors: every randomised factor of this hand (form, finger-forearm angle, wrist
            flexion, roll, thumb, hand size, finger thickness, sleeve, occluder, sensor, ...).
    """

    person: int
    arm: str
    form: str
    direction: np.ndarray
    direction_world: np.ndarray
    hand_point: np.ndarray
    fingertip: np.ndarray
    mcp: np.ndarray
    hand_box: Box | None
    visible_pixels: int
    distance_m: float
    band: str
    angle_to_los_deg: float = float("nan")
    factors: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class PersonTruth:
    """Ground truth of one person: box, centre and keypoints."""

    person: int
    box: Box | None
    center: np.ndarray
    center_world: np.ndarray
    keypoints_world: dict[str, np.ndarray]
    keypoints_cam: dict[str, np.ndarray]
    keypoints_px: dict[str, np.ndarray]
    keypoints_visible: dict[str, bool]
    pointing_arms: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class SynthTruth:
    hands: tuple[HandTruth, ...]
    people: tuple[PersonTruth, ...]

    @property
    def hand(self) -> HandTruth:
        """The first pointing hand."""
        return self.hands[0]

    @property
    def hand_box(self) -> Box | None:
        return self.hands[0].hand_box if self.hands else None

    @property
    def person_box(self) -> Box | None:
        return self.people[self.hands[0].person].box if self.hands else None


@dataclass(frozen=True, eq=False)
class SynthSample:
    """A rendered frame with its ground truth and the per-pixel part labels.

    Attributes:
        frame: the RGB-D frame (z depth, metres, with sensor artefacts).
        truth: the ground truth.
        ideal_depth: (H, W) float32 depth before sensor artefacts.
        part_labels: (H, W) int32 index into ``part_names`` (-1 = background/nothing).
        part_names: names like ``"p0/right_hand_index1"``, ``"wall"``, ``"floor"``.
        spec: the scene specification (render it again to get the same frame).
    """

    frame: RGBDFrame
    truth: SynthTruth
    ideal_depth: np.ndarray
    part_labels: np.ndarray
    part_names: tuple[str, ...]
    spec: SceneSpec

    def mask_of(self, prefix: str) -> np.ndarray:
        """(H, W) bool mask of pixels whose part name starts with ``prefix``."""
        ids = [i for i, n in enumerate(self.part_names) if n.startswith(prefix)]
        return np.isin(self.part_labels, ids)
