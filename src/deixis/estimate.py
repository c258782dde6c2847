"""From an RGB-D frame and a hand box to a 3D pointing direction (the first system's stage 2).

Example:
    >>> from deixis.synth import render_pointing_scene
    >>> scene = render_pointing_scene(seed=3)
    >>> res = estimate_hand_direction(scene.frame, scene.truth.hand_box,
    ...                               human_box=scene.truth.person_box)
    >>> res.estimate.ok
    True
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from deixis.camera import Intrinsics, pixel_rays
from deixis.direction.hand_geometry import DirectionEstimate, estimate_direction
from deixis.direction.registry import check_method_params
from deixis.errors import InputError
from deixis.frame import Box, RGBDFrame, check_box
from deixis.segment import PERSON_AREA_M2, Segment, segment_box

__all__ = ["HandDirection", "box_exit_point", "estimate_hand_direction", "human_reference"]

SIGN_RULES = ("auto", "human")


def box_exit_point(seg: Segment, min_pixels: int = 3) -> np.ndarray | None:
    """Where the hand segment leaves its box: the mean 3D point of its pixels on the box edge.

    A hand box holds the hand and is crossed by the arm, so the segment touches the box edge at
    the wrist; the fingertip, with the box's margin, does not. Returns None when fewer than
    ``min_pixels`` touch the edge or when they lie on more than two sides (the box cuts through
    the hand, or the box is tight all round).
    """
    if not seg.ok or seg.box is None:
        return None
    u, v = seg.pixels_uv[:, 0], seg.pixels_uv[:, 1]
    b = seg.box
    sides = [u == b.x0, u == b.x1 - 1, v == b.y0, v == b.y1 - 1]
    edge = sides[0] | sides[1] | sides[2] | sides[3]
    if edge.sum() < min_pixels or sum(bool(s.any()) for s in sides) > 2:
        return None
    return np.asarray(seg.points_cam[edge].mean(axis=0), dtype=np.float64)


def _near_finger(seg: Segment, mcp: np.ndarray, tip: np.ndarray, radius_px: float) -> int:
    """How many of the segment's pixels lie within ``radius_px`` of the 2D segment MCP-tip.

    (Counting only the finger's distal half, or a wider radius, was measured worse on the tuning
    family: with detector noise it switches away from the hand more often than it should.)"""
    uv = seg.pixels_uv.astype(np.float64)
    d = tip - mcp
    L2 = float(d @ d)
    t = np.clip(((uv - mcp) @ d) / L2, 0.0, 1.0) if L2 > 1e-9 else np.zeros(len(uv))
    gap = uv - (mcp + t[:, None] * d)
    return int((np.einsum("ij,ij->i", gap, gap) <= radius_px * radius_px).sum())


#: Pixels of the finger's distal half a segment needs to count as the hand's.
FINGER_PIXELS = 3


def _segment_on_keypoints(frame: RGBDFrame, box: Box, seg: Segment, mcp: np.ndarray, tip: np.ndarray,
                          hand_mask: np.ndarray | None, threshold_m: float, min_points: int | str,
                          score: str, tries: int = 3) -> Segment:
    """The segment the 2D finger lies on: when the chosen one (e.g. an object in front of the
    hand) holds hardly any pixels along the finger, the next segment without it is tried, and
    the one with most such pixels taken."""
    best, best_n = seg, _near_finger(seg, mcp, tip, 4.0)
    if best_n >= FINGER_PIXELS:
        return seg
    mask = np.ones(frame.shape, bool) if hand_mask is None else np.asarray(hand_mask, bool).copy()
    cur = seg
    for _ in range(tries):
        mask[cur.pixels_uv[:, 1], cur.pixels_uv[:, 0]] = False
        cur = segment_box(frame.depth_z, frame.camera.intrinsics, box, mask=mask, threshold_m=threshold_m,
                          min_points=min_points, score=score)  # type: ignore[arg-type]
        if not cur.ok:
            break
        n = _near_finger(cur, mcp, tip, 4.0)
        if n > best_n:
            best, best_n = cur, n
        if n >= FINGER_PIXELS:
            break
    return best


@dataclass(frozen=True, eq=False)
class HandDirection:
    """Everything the box-to-direction stage produced.

    Attributes:
        hand_box: the (clipped) hand box.
        segment: the 3D hand segment.
        human_segment: the 3D human segment when a human box or mask was given.
        human_center: (3,) the human reference used for the sign, camera frame, or None.
        estimate: the direction (``estimate.direction`` in the camera frame).
        timing_ms: per-stage times: ``segment``, ``human``, ``direction``, ``total``.
    """

    hand_box: Box
    segment: Segment
    human_segment: Segment | None
    human_center: np.ndarray | None
    estimate: DirectionEstimate
    timing_ms: dict[str, float] = field(default_factory=dict)

    @property
    def sigma_deg(self) -> float | None:
        """The estimate's predicted angular error (68% radius), degrees; None on failure."""
        return self.estimate.sigma_deg

    @property
    def uncertain(self) -> bool:
        """True when the estimate should not be trusted (see ``estimate.uncertain_reasons``)."""
        return self.estimate.uncertain


def human_reference(
    frame: RGBDFrame,
    human_box: Box | tuple[int, int, int, int] | None = None,
    human_mask: np.ndarray | None = None,
    exclude: np.ndarray | None = None,
    threshold_m: float = 0.05,
) -> tuple[Segment | None, np.ndarray | None]:
    """The human segment and its centre (the sign reference), from a box and/or a mask.

    Args:
        frame: the RGB-D frame.
        human_box: the person's pixel box.
        human_mask: (H, W) bool person mask (e.g. selfie segmentation); alone it means the whole
            image restricted to the mask.
        exclude: (N, 2) pixel (u, v) to leave out (the hand's own pixels).
    """
    if human_box is None and human_mask is None:
        return None, None
    h, w = frame.shape
    box = check_box(human_box, w, h, "human_box") if human_box is not None else Box(0, 0, w, h)
    mask = None if human_mask is None else np.asarray(human_mask, bool).copy()
    if exclude is not None and len(exclude):
        mask = np.ones((h, w), bool) if mask is None else mask
        mask[exclude[:, 1], exclude[:, 0]] = False
    # a centre needs few pixels: every 4th pixel of the person box in each direction
    seg = segment_box(frame.depth_z, frame.camera.intrinsics, box, mask=mask,
                      threshold_m=threshold_m, object_area_m2=PERSON_AREA_M2, stride=4)
    return seg, (seg.center if seg.ok else None)


def _ideal_pixels(uv: np.ndarray, intr: Intrinsics) -> np.ndarray:
    """Pixels with the lens distortion removed (unchanged for a distortion-free camera)."""
    if not intr.distortion:
        return uv
    rays = pixel_rays(np.asarray(uv, np.float64), intr)
    return np.stack([rays[:, 0] * intr.fx + intr.cx, rays[:, 1] * intr.fy + intr.cy], axis=1)


def estimate_hand_direction(
    frame: RGBDFrame,
    hand_box: Box | tuple[int, int, int, int],
    *,
    human_box: Box | tuple[int, int, int, int] | None = None,
    human_mask: np.ndarray | None = None,
    human_center: np.ndarray | None = None,
    hand_mask: np.ndarray | None = None,
    method: str | None = None,
    threshold_m: float = 0.05,
    min_points: int | str = "auto",
    score: str = "nearest",
    noise: str = "kinect",
    sign: str = "auto",
    arm_point: np.ndarray | None = None,
    index_mcp_px: tuple[float, float] | np.ndarray | None = None,
    index_tip_px: tuple[float, float] | np.ndarray | None = None,
    **method_params: Any,
) -> HandDirection:
    """Segment the hand inside ``hand_box`` and estimate its pointing direction.

    Args:
        frame: the registered RGB-D frame.
        hand_box: the hand's pixel box (x0, y0, x1, y1).
        human_box, human_mask: where the person is; its centre fixes the direction's sign.
        human_center: (3,) camera-frame human centre, when known otherwise (skips the human
            segmentation).
        hand_mask: optional (H, W) bool mask restricting the hand pixels.
        method: direction method name (see :data:`deixis.direction.DIRECTION_METHODS`).
        threshold_m, min_points, score: segmentation parameters (see
            :func:`deixis.segment.segment_box`).
        noise: noise model name for the Davis-Kahan bound.
        sign: ``"auto"``: the end away from where the arm leaves the box (see
            :func:`box_exit_point`), else away from the human, else the thin end;
            ``"human"``: the seed's rule (away from the human), else the thin end.
        arm_point: (3,) camera-frame point on the arm side (e.g. a detected wrist); overrides
            the box-exit point.
        index_mcp_px, index_tip_px: (u, v) pixels of the index knuckle and fingertip from a
            hand-landmark detector (MediaPipe Hands landmarks 5 and 8, in pixels of this
            frame); the default method ``keypoint_refined`` fits the finger along them and falls
            back to ``distal_line`` without them.
        **method_params: passed to the direction method (checked first: an unknown one
            raises :class:`~deixis.errors.InputError` before any work).

    Returns:
        A :class:`HandDirection`; failures are in ``estimate.status``/``reason``.
    """
    t0 = time.perf_counter()
    if sign not in SIGN_RULES:
        raise InputError(f"sign must be one of {SIGN_RULES}, got {sign!r}")
    check_method_params(method, method_params)
    kp: dict[str, np.ndarray] = {}
    for key, val in (("index_mcp_px", index_mcp_px), ("index_tip_px", index_tip_px)):
        if val is not None:
            arr = np.asarray(val, dtype=np.float64)
            if arr.shape != (2,) or not np.all(np.isfinite(arr)):
                raise InputError(f"{key} must be a finite (u, v) pixel pair, got {val!r}")
            kp[key] = arr
    if len(kp) == 1:
        raise InputError("give both index_mcp_px and index_tip_px, or neither")
    h, w = frame.shape
    box = check_box(hand_box, w, h, "hand_box")
    seg = segment_box(frame.depth_z, frame.camera.intrinsics, box, mask=hand_mask,
                      threshold_m=threshold_m, min_points=min_points,  # type: ignore[arg-type]
                      score=score)
    if seg.ok and kp:
        seg = _segment_on_keypoints(frame, box, seg, kp["index_mcp_px"], kp["index_tip_px"],
                                    hand_mask, threshold_m, min_points, score)
    t1 = time.perf_counter()
    human_seg = None
    center = None if human_center is None else np.asarray(human_center, dtype=np.float64)
    if center is None and (human_box is not None or human_mask is not None):
        human_seg, center = human_reference(frame, human_box, human_mask,
                                            exclude=seg.pixels_uv if seg.ok else None,
                                            threshold_m=threshold_m)
    t2 = time.perf_counter()
    if seg.ok:
        arm = arm_point if arm_point is not None else (box_exit_point(seg) if sign == "auto" else None)
        intr = frame.camera.intrinsics
        # pixel-space methods work in pinhole terms: give them the pixels the lens would have
        # made without distortion, as the 3D points were back-projected (camera.pixel_rays)
        pixels = _ideal_pixels(seg.pixels_uv, intr)
        kp = {k: _ideal_pixels(v[None], intr)[0] for k, v in kp.items()}
        est = estimate_direction(seg.points_cam, method=method, human_center=center,
                                 arm_point=arm, noise=noise, focal_px=intr.fx,
                                 pixels_uv=pixels, intrinsics=intr,
                                 index_mcp_px=kp.get("index_mcp_px"), index_tip_px=kp.get("index_tip_px"),
                                 **method_params)
    else:
        est = DirectionEstimate(status="failed", reason=f"segmentation: {seg.reason}",
                                method=method or "")
    t3 = time.perf_counter()
    timing = {"segment": (t1 - t0) * 1e3, "human": (t2 - t1) * 1e3,
              "direction": (t3 - t2) * 1e3, "total": (t3 - t0) * 1e3}
    return HandDirection(box, seg, human_seg, center, est, timing)
