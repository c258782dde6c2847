"""Wide randomisation of the generator, and the *families* the evaluation holds out.

The seed's variations (:func:`deixis.synth.sample_scene` without a variation) leave many
things fixed: one hand size, one finger thickness, the thumb tucked, bare forearms, the finger
within 30 deg of the forearm, no occluders, few directions toward the camera, one sensor. A
:class:`Variation` widens them, and every factor drawn is recorded in the ground truth
(``HandTruth.factors``, the ``meta/`` files of a written data set):

- finger-forearm angle 0-50 deg (finger vs hand axis, wrist deviation, wrist flexion and
  extension of +-40 deg), palm roll over 160 deg;
- thumb ``tucked`` / ``out`` / ``up``; hand size 0.8-1.2x; finger thickness 0.8-1.3x;
- sleeve to the wrist, a cuff behind it, or a bare forearm;
- a hand partly occluded by an object or the other hand (between hand and camera);
- a share of directions 10-30 deg from the line of sight (pointing near the camera);
- the sensor: ``kinect_v1``, ``realsense_d435`` or ``azure_kinect`` (see
  :mod:`deixis.synth.sensor`).

Families (:data:`FAMILIES`) cross the three sensors with two *person variants* that make
different generator choices, so a method tuned on one family meets hands, sleeves, thumbs,
occluders, clutter and sensor artefacts it has not seen:

- variant ``a``: smaller hands (0.8-1.05x), thinner fingers (0.8-1.1x), thumb tucked or out,
  bare forearms or cuffs, occluding objects (spheres, boxes), box and sphere clutter, people
  0.85-1.0x;
- variant ``b``: larger hands (0.95-1.2x), thicker fingers (1.0-1.3x), thumb tucked or up,
  sleeves or bare forearms, the other hand as occluder, ellipsoid and box clutter, people
  1.0-1.12x.

``kinect_v1-a`` is the *tuning* family (:data:`TUNING_FAMILIES`): every hand-made parameter
choice and the sigma calibration of the methods without a learned part use it alone; the other
five are held out from those (:data:`HELD_OUT_FAMILIES`). The learned refinement of the
default is trained on all six (other seeds than the benchmark's) and judged leaving one family,
or one sensor, out (:mod:`deixis.training.refine_lofo`).

Example:
    >>> v = FAMILIES["realsense_d435-b"]
    >>> v.sensor, v.thumbs
    ('realsense_d435', ('tucked', 'up'))
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from deixis.errors import InputError
from deixis.synth.body import HAND_FORMS, PointingArm, finger_forearm_deg, rotate

__all__ = [
    "FAMILIES",
    "HELD_OUT_FAMILIES",
    "TUNING_FAMILIES",
    "Variation",
    "get_family",
    "hand_factors",
    "occluder_item",
    "sample_wide_arm",
    "toward_camera",
]


@dataclass(frozen=True)
class Variation:
    """Ranges of the wide randomisation (see the module docstring)."""

    name: str = "wide"
    sensor: str = "kinect_v1"
    hand_scale: tuple[float, float] = (0.8, 1.2)
    finger_radius_scale: tuple[float, float] = (0.8, 1.3)
    thumbs: tuple[str, ...] = ("tucked", "out", "up")
    sleeves: tuple[str, ...] = ("none", "sleeve", "cuff")
    occluders: tuple[str, ...] = ("object", "other_hand")
    occlusion_p: float = 0.25
    near_los_p: float = 0.3
    near_los_deg: tuple[float, float] = (10.0, 30.0)
    max_finger_forearm_deg: float = 50.0
    wrist_flex_deg: float = 40.0
    clutter_kinds: tuple[str, ...] = ("box", "ellipsoid", "sphere")
    person_scale: tuple[float, float] = (0.85, 1.12)
    one_finger_p: float = 0.65


# the two person variants; a family is one of them on one sensor
_A = Variation(hand_scale=(0.8, 1.05), finger_radius_scale=(0.8, 1.1), thumbs=("tucked", "out"),
               sleeves=("none", "cuff"), occluders=("object",), clutter_kinds=("box", "sphere"),
               person_scale=(0.85, 1.0))
_B = Variation(hand_scale=(0.95, 1.2), finger_radius_scale=(1.0, 1.3), thumbs=("tucked", "up"),
               sleeves=("sleeve", "none"), occluders=("other_hand",), clutter_kinds=("ellipsoid", "box"),
               person_scale=(1.0, 1.12))

#: The evaluation families: sensor x person variant.
FAMILIES: dict[str, Variation] = {
    f"{sensor}-{v}": replace(variant, name=f"{sensor}-{v}", sensor=sensor)
    for sensor in ("kinect_v1", "realsense_d435", "azure_kinect")
    for v, variant in (("a", _A), ("b", _B))
}
#: Families every choice (method, parameters, sigma calibration) was made on.
TUNING_FAMILIES: tuple[str, ...] = ("kinect_v1-a",)
#: Families never used for choosing: the figures that count.
HELD_OUT_FAMILIES: tuple[str, ...] = tuple(f for f in FAMILIES if f not in TUNING_FAMILIES)


def get_family(name: str | Variation) -> Variation:
    """A family by name, ``"wide"`` (every range at once, Kinect v1) or a :class:`Variation`."""
    if isinstance(name, Variation):
        return name
    if name == "wide":
        return Variation()
    try:
        return FAMILIES[name]
    except KeyError:
        raise InputError(f"unknown family {name!r}; expected 'wide' or one of {sorted(FAMILIES)}") from None


def _u(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    return float(rng.uniform(*lo_hi))


def sample_wide_arm(rng: np.random.Generator, direction: np.ndarray, form: str | None,
                    var: Variation, side: str) -> PointingArm:
    """A pointing arm with the wide ranges; the finger-forearm angle stays within the maximum."""
    form = form or (HAND_FORMS[0] if rng.random() < var.one_finger_p else HAND_FORMS[1])
    bent = rng.random() < 0.35
    base = PointingArm(
        direction=direction, form=form,
        elbow_flex_deg=float(rng.uniform(30, 75)) if bent else float(rng.uniform(0, 10)),
        finger_bend_deg=float(rng.uniform(0, 12) if rng.random() < 0.7 else rng.uniform(12, 30)),
        roll_deg=float(rng.uniform(-120, 40)),
        reach=float(rng.uniform(0.95, 1.0)),
        hand_scale=_u(rng, var.hand_scale),
        finger_radius_scale=_u(rng, var.finger_radius_scale),
        thumb=str(rng.choice(var.thumbs)),
        sleeve=str(rng.choice(var.sleeves)),
    )
    target = float(rng.uniform(0.0, var.max_finger_forearm_deg))
    # split the wanted finger-forearm angle between the finger, the wrist's deviation and its
    # flexion, then scale the three so the combination lands on the target
    hand_dev = float(rng.uniform(0, 0.45 if form == "one_finger" else 0.15))
    wrist_dev = float(rng.uniform(0, 0.4))
    flex = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 1.0))
    azimuth = float(rng.uniform(0, 2 * np.pi))

    def arm_at(k: float) -> PointingArm:
        return replace(base, hand_dev_deg=hand_dev * k, wrist_dev_deg=wrist_dev * k,
                       dev_azimuth_rad=azimuth,
                       wrist_flex_deg=float(np.clip(flex * k, -var.wrist_flex_deg, var.wrist_flex_deg)))

    k = target
    for _ in range(3):
        got = finger_forearm_deg(arm_at(k), side)
        if got < 1e-3 or abs(got - target) < 1.0:
            break
        k *= target / got
    arm = arm_at(k)
    while finger_forearm_deg(arm, side) > var.max_finger_forearm_deg and k > 1e-3:
        k *= 0.9
        arm = arm_at(k)
    return arm


def toward_camera(rng: np.random.Generator, hand_world: np.ndarray, cam_world: np.ndarray,
                  angle_range_deg: tuple[float, float]) -> np.ndarray:
    """A direction from the hand that passes ``angle_range_deg`` off the camera."""
    los = cam_world - hand_world
    los = los / np.linalg.norm(los)
    axis = np.cross(los, rng.normal(size=3))
    return rotate(los, axis, np.radians(rng.uniform(*angle_range_deg)))


def occluder_item(rng: np.random.Generator, hand_world: np.ndarray, cam_world: np.ndarray,
                  kind: str, hand_scale: float = 1.0, finger_dir: np.ndarray | None = None,
                  ) -> tuple[str, np.ndarray, np.ndarray, np.ndarray, tuple[float, float, float]]:
    """A clutter item between the camera and the hand that hides part of it.

    ``kind``: ``"object"`` (a sphere or box of 2.5-5 cm) or ``"other_hand"`` (a palm-sized
    ellipsoid). It sits 8-25 cm in front of the hand (``hand_world``: the wrist end), shifted
    sideways away from ``finger_dir`` so it hides the palm, thumb or wrist, not the finger.
    """
    los = cam_world - hand_world
    dist = float(np.linalg.norm(los))
    los = los / dist
    # sideways, but never over the finger: the side away from where the hand points
    side = np.cross(los, rng.normal(size=3))
    if finger_dir is not None and float(side @ finger_dir) > 0:
        side = -side
    side /= np.linalg.norm(side)
    gap = min(float(rng.uniform(0.08, 0.25)), 0.5 * dist)
    center = hand_world + los * gap + side * float(rng.uniform(0.04, 0.08)) * hand_scale
    yaw = rng.uniform(0, np.pi)
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1.0]])
    if kind == "other_hand":
        half = np.array([0.085, 0.045, 0.022]) * hand_scale
        return ("occluder_ellipsoid", center, rot, half, (0.86, 0.66, 0.55))
    cr, cg, cb = (float(c) for c in rng.uniform(0.1, 0.9, 3))
    color = (cr, cg, cb)
    r = float(rng.uniform(0.025, 0.05))
    if rng.random() < 0.5:
        return ("occluder_sphere", center, rot, np.array([r, r, r]), color)
    return ("occluder_box", center, rot, np.array([r, r * 0.8, r * 1.4]), color)


def hand_factors(spec: Any, pid: int, arm: str, los_deg: float) -> dict[str, Any]:
    """Every randomised factor of one pointing hand of a scene (``SceneSpec``)."""
    p = next(q for q in spec.people if q.person == pid)
    a = p.arms[arm]
    return {
        "family": spec.family, "sensor": spec.sensor, "form": a.form,
        "finger_forearm_deg": finger_forearm_deg(a, arm), "angle_to_los_deg": los_deg,
        "wrist_flex_deg": a.wrist_flex_deg, "hand_dev_deg": a.hand_dev_deg,
        "wrist_dev_deg": a.wrist_dev_deg, "roll_deg": a.roll_deg,
        "elbow_flex_deg": a.elbow_flex_deg, "finger_bend_deg": a.finger_bend_deg,
        "thumb": a.thumb, "hand_scale": a.hand_scale, "finger_radius_scale": a.finger_radius_scale,
        "sleeve": a.sleeve, "occluder": spec.occluder, "person_scale": p.scale,
        "clutter": len([c for c in spec.clutter if not c[0].startswith("occluder_")]),
    }
