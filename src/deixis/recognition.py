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

The evidence is a logistic score; an arm starts pointing above ``on`` and keeps pointing while
above ``off`` (hysteresis over frames, per person and arm), so a point does not flicker.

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

    def to_dict(self) -> dict[str, object]:
        f = self.features
        return {"person": self.person, "arm": self.arm, "pointing": self.pointing,
                "score": round(self.score, 3), "why": self.why,
                "elbow_angle_deg": None if f is None else round(f.elbow_angle_deg, 1),
                "bend_deg": None if f is None else round(f.bend_deg, 1),
                "lift_deg": None if f is None else round(f.lift_deg, 1),
                "extension": None if f is None else round(f.extension, 3),
                "gesture_score": None if self.gesture_score is None else round(self.gesture_score, 3)}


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
            return v / n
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
    return ArmFeatures(_angle(upper, sw), _angle(upper, fore), _angle(sw, down),
                       reach / length if length > 1e-6 else 0.0, reach, forward)


def _logistic(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-max(min(x, 40.0), -40.0)))


def decide(f: ArmFeatures, gesture_score: float | None = None, *, on: float = 0.5) -> ArmState:
    """One frame's decision for one arm (no hysteresis): score, pointing and the reason."""
    if f.reach_m > MAX_REACH_M:
        return ArmState(-1, "", False, 0.0, f"wrist {f.reach_m:.2f} m from its shoulder: out of reach", f,
                        gesture_score)
    # lift: -3 at hanging (0 deg), 0 at 45 deg, +3 at 90 deg and above
    lift = max(min((f.lift_deg - 45.0) / 15.0, 3.0), -3.0)
    # pointing at the camera: the wrist well in front of the shoulder lifts the arm as much
    fwd = max(min((f.forward_m - 0.25) / 0.08, 3.0), -1.0) if f.forward_m > 0.15 else 0.0
    lift = max(lift, fwd)
    # bend: 0 up to 40 deg, then down to -3 at 110 deg
    bend = -max(min((f.bend_deg - 40.0) / 23.0, 3.0), 0.0)
    # extension: a straight arm reaches ~0.95 of its length, a folded one under 0.6
    ext = max(min((f.extension - 0.7) / 0.08, 2.0), -2.0)
    x = lift + 0.6 * bend + 0.5 * ext
    hand = 0.0
    if gesture_score is not None:
        p = min(max(gesture_score, 0.02), 0.98)
        hand = 0.8 * math.log(p / (1 - p))
        # a hand can tip a raised arm, not lift a resting one
        if lift < 0:
            hand = min(hand, 0.0)
        x += max(min(hand, 2.5), -2.5)
    score = _logistic(x)
    ok = score >= on
    parts = [f"lift {f.lift_deg:.0f}°", f"bend {f.bend_deg:.0f}°", f"extension {f.extension:.2f}"]
    if fwd > 0:
        parts.append(f"wrist {f.forward_m:.2f} m toward the camera")
    if gesture_score is not None:
        parts.append(f"hand p(pointing) {gesture_score:.2f}")
    if ok:
        why = "pointing: " + ", ".join(parts)
    elif lift < 0:
        why = f"arm down (lift {f.lift_deg:.0f}°)"
    elif bend < -1.5:
        why = f"elbow folded (bend {f.bend_deg:.0f}°)"
    elif ext < 0:
        why = f"wrist close to the body (extension {f.extension:.2f})"
    else:
        why = "not pointing: " + ", ".join(parts)
    return ArmState(-1, "", ok, score, why, f, gesture_score)


class ArmDecider:
    """Per-(person, arm) hysteresis over :func:`decide` (see the module docstring).

    Args:
        on: score at which an arm starts pointing; off: score below which it stops.
        forget_after: frames without a decision after which an arm's state is dropped.
    """

    def __init__(self, *, on: float = 0.6, off: float = 0.4, forget_after: int = 30) -> None:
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
        return ArmState(person, arm, st.pointing, st.score, st.why, features, gesture_score)

    def tick(self) -> None:
        """Age the remembered arms by one frame and forget the ones not seen for long."""
        for k in list(self._active):
            self._active[k] += 1
            if self._active[k] > self.forget_after:
                del self._active[k]
