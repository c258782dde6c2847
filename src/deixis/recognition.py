"""Is this arm pointing? A decision from the arm's 3D kinematics over time, with the hand's
gesture as evidence, not as a gate.

The thesis recognises pointing by the elbow angle alone (eq. 4-6: the angle at the shoulder
between shoulder->elbow and shoulder->wrist). On real people that fails both ways: an arm
hanging to the knee is straight, and people point up with a bent elbow. Each arm is scored
instead from evidence that a pointing arm shows and a resting one does not (angles in degrees,
lengths in metres, all in 3D; the torso's own "down" is the shoulder->hip direction, so a seated
or tilted person and a camera of unknown pose are handled alike):

- **lift**: the angle between shoulder->wrist and the torso's down. A hanging or resting arm is
  below about 35 deg (hands on the knees of a seated person included, whose forearms rest
  forward); a pointing arm is lifted away from the torso.
- **bend**: the elbow's flexion (0 = straight). A folded arm (hands at the chest) bends past
  about 100 deg.
- **extension**: how far the wrist is from the torso: its distance from the shoulder over the
  arm's length (0..1), and its reach beyond the body's front (toward the camera, for people who
  point at the robot: foreshortened in the image but plain in depth).
- **hand**: the gesture classifier's probability that the hand on this arm points, when a hand
  was found there. It adds (or removes) evidence in log-odds; a closed hand at the end of a
  raised straight arm is still a point (the thesis' rule), and a resting hand classified
  "pointing" is not.
- **reach**: a wrist further from its own shoulder than an arm can reach (a left/right swap or a
  wrist lifted onto the background) is not trusted: no decision for that arm in that frame.

The evidence gives a score in 0..1 (:func:`decide`); an arm starts pointing above ``on`` and
keeps pointing while above ``off`` (hysteresis over frames, per person and arm), so a point
does not flicker.

Example:
    >>> j = {"right_shoulder": np.array([0.2, 0.0, 2.0]), "right_elbow": np.array([0.45, 0.0, 2.0]),
    ...      "right_wrist": np.array([0.7, 0.0, 2.0]), "right_hip": np.array([0.15, 0.5, 2.0])}
    >>> f = arm_features(j, "right", image_down=np.array([0.0, 1.0, 0.0]))
    >>> round(f.lift_deg), round(f.bend_deg), decide(f).pointing
    (96, 0, True)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["ArmDecider", "ArmFeatures", "ArmState", "arm_features", "decide", "torso_down"]

ARMS = ("left", "right")
#: an arm reaches at most this far from its shoulder (upper arm + forearm, generous)
MAX_REACH_M = 0.85


@dataclass(frozen=True)
class ArmFeatures:
    """3D evidence about one arm in one frame (see the module docstring)."""

    elbow_angle_deg: float  # the thesis' eq. 4-6 (angle at the shoulder)
    bend_deg: float  # elbow flexion, 0 = straight
    lift_deg: float  # shoulder->wrist against the torso's down
    extension: float  # |shoulder->wrist| / (upper arm + forearm)
    reach_m: float  # |shoulder->wrist|
    forward_m: float  # how far the wrist is in front of the shoulders, toward the camera
    body_gap_m: float | None = None  # wrist to the nearest of torso and thighs (None: no hips)
    direction: tuple[float, float, float] = (0.0, 0.0, 0.0)  # unit shoulder->wrist


@dataclass(frozen=True)
class ArmState:
    """The decision for one arm in one frame."""

    person: int
    arm: str
    pointing: bool
    score: float
    why: str
    features: ArmFeatures | None = None
    gesture_score: float | None = None
    posture: str = ""


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if na < 1e-9 or nb < 1e-9:
        return 0.0
    return math.degrees(math.acos(max(-1.0, min(1.0, float(a @ b) / (na * nb)))))


def torso_down(joints: Mapping[str, np.ndarray], image_down: np.ndarray) -> np.ndarray:
    """The torso's down (unit): shoulders' midpoint -> hips' midpoint, else ``image_down``."""
    sh = [joints[k] for k in ("left_shoulder", "right_shoulder") if k in joints]
    hp = [joints[k] for k in ("left_hip", "right_hip") if k in joints]
    if sh and hp:
        v = np.mean(hp, axis=0) - np.mean(sh, axis=0)
        n = float(np.linalg.norm(v))
        if n > 0.15:  # a torso shorter than 15 cm is a bad lift, not a body
            return np.asarray(v / n, dtype=np.float64)
    d = np.asarray(image_down, float)
    return d / max(float(np.linalg.norm(d)), 1e-9)


def arm_features(joints: Mapping[str, np.ndarray], arm: str, *, image_down: np.ndarray,
                 toward_camera: np.ndarray | None = None) -> ArmFeatures | None:
    """The evidence of one arm from 3D joints (any frame; ``image_down`` and ``toward_camera``
    are unit vectors in that frame), or None when the shoulder, elbow or wrist is missing."""
    s, e, w = (joints.get(f"{arm}_{k}") for k in ("shoulder", "elbow", "wrist"))
    if s is None or e is None or w is None:
        return None
    down = torso_down(joints, image_down)
    upper, fore, sw = e - s, w - e, w - s
    length = float(np.linalg.norm(upper) + np.linalg.norm(fore))
    reach = float(np.linalg.norm(sw))
    forward = 0.0
    if toward_camera is not None:
        forward = float(sw @ np.asarray(toward_camera, float))
    unit = sw / reach if reach > 1e-9 else np.zeros(3)
    return ArmFeatures(_angle(upper, sw), _angle(upper, fore), _angle(sw, down),
                       reach / length if length > 1e-6 else 0.0, reach, forward, _body_gap(joints, w),
                       (float(unit[0]), float(unit[1]), float(unit[2])))


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip((p - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def _body_gap(joints: Mapping[str, np.ndarray], wrist: np.ndarray) -> float | None:
    """Distance (m) from the wrist to the torso axis (shoulders' to hips' midpoint) and to each
    thigh (hip -> knee): a hand resting on the lap or the body is within ~15 cm."""
    sh = [joints[k] for k in ("left_shoulder", "right_shoulder") if k in joints]
    hp = [joints[k] for k in ("left_hip", "right_hip") if k in joints]
    if not sh or not hp:
        return None
    gaps = [_segment_distance(wrist, np.mean(sh, axis=0), np.mean(hp, axis=0))]
    for side in ("left", "right"):
        hip, knee = joints.get(f"{side}_hip"), joints.get(f"{side}_knee")
        if hip is not None and knee is not None:
            gaps.append(_segment_distance(wrist, hip, knee))
    return min(gaps)


def _hand_shift(p: float | None, weight: float) -> float:
    return 0.0 if p is None else weight * 2.0 * (min(max(p, 0.0), 1.0) - 0.5)


def decide(f: ArmFeatures, gesture_score: float | None = None, *, on: float = 0.55) -> ArmState:
    """One frame's decision for one arm (no hysteresis): score, pointing and the reason.

    The arm is in one of four postures, from the evidence in the module docstring:

    - **down** (lift under 40 deg, unless the wrist is 30 cm in front of the shoulder and the
      arm is lifted at least 25 deg): not pointing, whatever the hand (score 0.1) -- except a
      straight arm (extension 0.9) lifted 25 deg or more, with its wrist 20 cm or more from the
      torso and the thighs, whose hand shows an index finger (p >= 0.7): pointing down (0.7);
    - **extended** (extension at least 0.85) and lifted at least 45 deg or reaching 30 cm toward
      the camera: pointing (0.8); the hand moves the score by at most 0.15, so a closed hand
      still points;
    - **bent** (extension 0.65-0.85) and lifted at least 55 deg: 0.6, moved by up to 0.35 by the
      hand (an index finger makes it a point, an open or closed hand does not);
    - **folded** (extension 0.45-0.65) with the wrist above the head (lift at least 130 deg):
      0.58, moved by up to 0.3 by the hand; lower, or with the wrist at the shoulder (extension
      under 0.45), not pointing.
    """
    g = gesture_score
    parts = [f"lift {f.lift_deg:.0f}°", f"extension {f.extension:.2f}", f"bend {f.bend_deg:.0f}°"]
    if f.forward_m >= 0.3:
        parts.append(f"wrist {f.forward_m:.2f} m toward the camera")
    if g is not None:
        parts.append(f"hand p(pointing) {g:.2f}")
    detail = ", ".join(parts)
    if f.reach_m > MAX_REACH_M:
        return ArmState(-1, "", False, 0.0, f"wrist {f.reach_m:.2f} m from its shoulder: out of reach", f, g)
    toward = f.forward_m >= 0.3 and f.lift_deg >= 25.0
    down_point = (f.lift_deg >= 25.0 and f.extension >= 0.9 and f.body_gap_m is not None
                  and f.body_gap_m >= 0.2 and g is not None and g >= 0.7)
    if f.lift_deg < 40.0 and not toward and down_point:
        score, posture = 0.7 + _hand_shift(g, 0.15), "straight arm pointing down, away from the body"
    elif f.lift_deg < 40.0 and not toward:
        score, posture = 0.1, "arm down"
    elif f.extension >= 0.85 and (f.lift_deg >= 45.0 or toward):
        score, posture = 0.8 + _hand_shift(g, 0.15), "extended arm"
    elif 0.65 <= f.extension < 0.85 and f.lift_deg >= 55.0:
        score, posture = 0.6 + _hand_shift(g, 0.35), "bent arm, raised"
    elif 0.45 <= f.extension < 0.65 and f.lift_deg >= 130.0:
        score, posture = 0.58 + _hand_shift(g, 0.3), "folded arm, hand above the head"
    elif f.extension < 0.65:
        score, posture = 0.15, "wrist close to the shoulder"
    else:
        score, posture = 0.3, "arm not raised enough"
    ok = score >= on
    why = f"{'pointing' if ok else 'not pointing'} ({posture}): {detail}"
    return ArmState(-1, "", ok, score, why, f, g, posture)


class ArmDecider:
    """Per-(person, arm) hysteresis over :func:`decide` (see the module docstring).

    Args:
        on: score at which an arm starts pointing; off: score below which it stops.
        forget_after: frames without a decision after which an arm's state is dropped.
    """

    def __init__(self, *, on: float = 0.55, off: float = 0.45, forget_after: int = 30) -> None:
        self.on, self.off, self.forget_after = on, off, forget_after
        self._active: dict[tuple[int, str], int] = {}  # key -> frames since last seen

    def update(self, person: int, arm: str, features: ArmFeatures | None,
               gesture_score: float | None = None) -> ArmState:
        key = (person, arm)
        if features is None:
            self._active.pop(key, None)
            return ArmState(person, arm, False, 0.0, "shoulder, elbow or wrist missing", None, gesture_score)
        was_on = key in self._active
        st = decide(features, gesture_score, on=self.off if was_on else self.on)
        if st.pointing:
            self._active[key] = 0
        else:
            self._active.pop(key, None)
        return ArmState(person, arm, st.pointing, st.score, st.why, features, gesture_score, st.posture)

    def update_person(self, person: int, features: Mapping[str, ArmFeatures | None],
                      gesture_scores: Mapping[str, float | None]) -> list[ArmState]:
        """Both arms of one person: :meth:`update` per arm, then arms spread to both sides (a
        T-pose, a stretch: both extended, lifted 60-120 deg, more than 150 deg apart) are not
        pointing unless a hand shows an index finger (p >= 0.7), which keeps that arm."""
        states = {arm: self.update(person, arm, features.get(arm), gesture_scores.get(arm)) for arm in ARMS}
        left, right = states["left"], states["right"]
        if left.pointing and right.pointing and left.features is not None and right.features is not None:
            lf, rf = left.features, right.features
            apart = _angle(np.array(lf.direction), np.array(rf.direction))
            if apart > 150.0 and all(60.0 <= f.lift_deg <= 120.0 for f in (lf, rf)):
                for arm, st in states.items():
                    if st.gesture_score is None or st.gesture_score < 0.7:
                        self._active.pop((person, arm), None)
                        states[arm] = ArmState(person, arm, False, min(st.score, 0.3),
                                               f"not pointing (arms spread {apart:.0f}° apart, no index finger): "
                                               + st.why.split(": ", 1)[-1], st.features, st.gesture_score,
                                               "arms spread")
        return [states[a] for a in ARMS]

    def tick(self) -> None:
        """Age the remembered arms by one frame and forget the ones not seen for long."""
        for k in list(self._active):
            self._active[k] += 1
            if self._active[k] > self.forget_after:
                del self._active[k]
