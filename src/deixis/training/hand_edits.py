"""The hand shapes people make, built from real landmark rows by per-finger edits.

The real rows (``hand-keypoints-open-fist-pointer``) hold open hands, fists and one-finger
pointers only. Every other common shape is a recombination of real fingers: each finger of a
real base hand is replaced by the same finger of another real hand that has it extended (an
open hand), curled (a fist) or pointing (a pointer), placed on the base hand's own knuckle. A
few shapes need one more edit: fingers closed together (flat hand, finger gun), the thumb
abducted to a given angle from the hand's axis (L, gun), the thumb tip moved onto a
half-curled index tip (OK, pinch).

Finger states per shape (thumb, index, middle, ring, little): ``E`` extended, ``C`` curled,
``P`` as in a real pointer (its index clearly extended, its other fingers as the real pointers
hold them), ``H`` half-curled, ``F`` the flat hand's flexed thumb. The two pointing forms of the first seed are the
index finger out with the others curled (thumb tucked, out, or as the real pointers hold it)
and the flat hand (fingers together, thumb flexed into the palm).

:class:`EditParams` sets the random ranges; the ``"train"`` and ``"test"`` presets differ
(wider jitter, partial curls, more foreshortening, weaker thumb flexion); a flat hand whose
thumb is a real fist's tucked thumb (``flat_thumb="donor"``) is a further test-only variant, and the bases and donors always
come from the rows of one split, so a shape measured on the test block is built from hands and
edit draws the training never saw.

Example:
    >>> pools = {0: open_rows, 1: fist_rows, 2: pointer_rows}  # doctest: +SKIP
    >>> lm = make_shape("victory", 200, pools, np.random.default_rng(0))  # doctest: +SKIP
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deixis.errors import InputError
from deixis.perception.hand_shape import FINGERS, align_hand

__all__ = ["EDIT_PRESETS", "POINTING_SHAPES", "SHAPES", "UNCLEAR_SHAPES", "EditParams",
           "close_fingers", "make_shape", "tilt"]

OPEN, FIST, POINTER = 0, 1, 2


@dataclass(frozen=True)
class Shape:
    """Finger states (thumb..little), target probability of pointing, and extra edits."""

    fingers: str
    target: float
    together: tuple[int, ...] = ()
    thumb_deg: tuple[float, float] | None = None
    touch: bool = False
    spread: bool = False
    rotate_deg: float = 0.0
    toward_camera: bool = False


SHAPES: dict[str, Shape] = {
    # pointing (the seed's two forms)
    "pointer, thumb tucked": Shape("CPCCC", 1.0),
    "pointer, thumb out": Shape("EPCCC", 1.0, thumb_deg=(10.0, 50.0)),
    "pointer, toward the camera": Shape("CPCCC", 1.0, toward_camera=True),
    "flat hand": Shape("FEEEE", 1.0, together=(1, 3, 4)),
    # not pointing
    "victory": Shape("CEECC", 0.0),
    "rock": Shape("CECCE", 0.0),
    "I love you": Shape("EECCE", 0.0),
    "L": Shape("EECCC", 0.0, thumb_deg=(75.0, 110.0)),
    "gun": Shape("EEECC", 0.0, together=(1,), thumb_deg=(65.0, 100.0)),
    "three": Shape("CEEEC", 0.0),
    "four": Shape("CEEEE", 0.0, spread=True),
    "call": Shape("ECCCE", 0.0),
    "thumbs up": Shape("ECCCC", 0.0),
    "thumbs down": Shape("ECCCC", 0.0, rotate_deg=180.0),
    "OK": Shape("EHEEE", 0.0, touch=True),
    "pinch": Shape("EHCCC", 0.0, touch=True),
    "middle finger": Shape("CCECC", 0.0),
    # unclear: trained towards a probability of 0.5, so they fall in the abstain band
    "index half-curled": Shape("CHCCC", 0.5),
    "hand half-closed": Shape("HHHHH", 0.5),
}
POINTING_SHAPES = tuple(k for k, s in SHAPES.items() if s.target == 1.0)
UNCLEAR_SHAPES = tuple(k for k, s in SHAPES.items() if s.target == 0.5)


@dataclass(frozen=True)
class EditParams:
    """Random ranges of the edits (degrees, ratios)."""

    jitter_deg: float = 8.0
    scale: tuple[float, float] = (0.92, 1.08)
    blend: tuple[float, float] = (0.85, 1.0)
    half: tuple[float, float] = (0.4, 0.6)
    together: tuple[float, float] = (0.8, 1.0)
    thumb_margin_deg: float = 0.0
    flat_thumb: str = "flex"  # "flex": into the palm; "donor": a real tucked fist thumb; "mix": either
    flex: tuple[float, float] = (0.8, 1.0)
    foreshorten: tuple[float, float] = (0.35, 0.8)


EDIT_PRESETS = {
    "train": EditParams(),
    # wider training ranges: the shipped recipe's (chosen by the blocked cross-validation)
    "wide": EditParams(jitter_deg=12.0, scale=(0.88, 1.12), blend=(0.8, 1.0), together=(0.72, 1.0),
                       flex=(0.7, 1.0), foreshorten=(0.25, 0.85)),
    # wider still (a selection candidate; it did not beat "wide")
    "wider": EditParams(jitter_deg=16.0, scale=(0.82, 1.18), blend=(0.7, 1.0), half=(0.38, 0.62),
                        together=(0.65, 1.0), thumb_margin_deg=-5.0, flex=(0.6, 1.0),
                        foreshorten=(0.2, 0.9)),
    "test": EditParams(jitter_deg=14.0, scale=(0.85, 1.15), blend=(0.75, 1.0), half=(0.42, 0.58),
                       together=(0.7, 1.0), thumb_margin_deg=-5.0, flex=(0.65, 1.0),
                       foreshorten=(0.3, 0.85)),
}


def _rot(v: np.ndarray, ang: np.ndarray) -> np.ndarray:
    """Rotate (N, k, 2) vectors by (N,) angles."""
    c, s = np.cos(ang)[:, None], np.sin(ang)[:, None]
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def _angle(v: np.ndarray) -> np.ndarray:
    return np.asarray(np.arctan2(v[..., 1], v[..., 0]))


def _pick(pool: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    return pool[rng.integers(0, len(pool), n)]


def _set_finger(out: np.ndarray, f: int, donor: np.ndarray, t: np.ndarray, p: EditParams,
                rng: np.random.Generator) -> None:
    base, *joints = FINGERS[f]
    n = len(out)
    rel_b = out[:, joints] - out[:, base : base + 1]
    rel_d = donor[:, joints] - donor[:, base : base + 1]
    rel = (1 - t)[:, None, None] * rel_b + t[:, None, None] * rel_d
    rel = _rot(rel, np.radians(rng.uniform(-p.jitter_deg, p.jitter_deg, n)))
    rel *= rng.uniform(*p.scale, n)[:, None, None]
    out[:, joints] = out[:, base : base + 1] + rel


def _close_onto(out: np.ndarray, fingers: tuple[int, ...], onto: int, frac: np.ndarray) -> None:
    target = _angle(out[:, FINGERS[onto][3]] - out[:, FINGERS[onto][0]])
    for f in fingers:
        base, *joints = FINGERS[f]
        ang = _angle(out[:, FINGERS[f][3]] - out[:, base])
        delta = np.angle(np.exp(1j * (target - ang))) * frac
        out[:, joints] = out[:, base : base + 1] + _rot(out[:, joints] - out[:, base : base + 1], delta)


def _abduct_thumb(out: np.ndarray, deg: np.ndarray) -> None:
    """Turn the thumb about its base to ``deg`` from the hand's axis (wrist -> middle knuckle),
    towards the thumb side (the aligned frame's +x; the axis is its -y)."""
    thumb = _angle(out[:, 4] - out[:, 1])
    delta = np.angle(np.exp(1j * (np.radians(deg - 90.0) - thumb)))
    out[:, 2:5] = out[:, 1:2] + _rot(out[:, 2:5] - out[:, 1:2], delta)


def _flex_thumb(out: np.ndarray, rng: np.random.Generator, amount: tuple[float, float] = (0.8, 1.0)) -> None:
    palm = (out[:, 0] + out[:, 5] + out[:, 9] + out[:, 17]) / 4.0
    for j, k in ((2, 0.3), (3, 0.6), (4, 0.8)):  # thumb joints pulled into the palm
        f = k * rng.uniform(*amount, len(out))
        out[:, j] = out[:, j] * (1 - f[:, None]) + palm * f[:, None]


def _touch(out: np.ndarray, rng: np.random.Generator) -> None:
    n = len(out)
    tip = out[:, 8] + rng.normal(0, 0.04, (n, 2))
    out[:, 4] = tip
    mid = (out[:, 2] + tip) / 2
    out[:, 3] = mid + 0.15 * (mid - out[:, 9])  # the thumb bows outwards, away from the palm


def _finger_reach(q: np.ndarray, f: int) -> np.ndarray:
    """How far finger ``f`` reaches: tip-to-wrist over base-knuckle-to-wrist distance, (N,)."""
    base, tip = FINGERS[f][0], FINGERS[f][3]
    return np.asarray(np.linalg.norm(q[:, tip], axis=1) / (np.linalg.norm(q[:, base], axis=1) + 1e-9))


def _clean(pool: np.ndarray, f: int, state: str, keep: float = 0.7) -> np.ndarray:
    """The donor rows whose finger ``f`` shows ``state`` clearly: the ``keep`` fraction that
    reach furthest (extended, pointing) or least (curled), so a mislabelled or end-on finger
    of the real data does not become an edited shape's finger."""
    if len(pool) < 4 or (state == "P" and f != 1):  # a pointer's other fingers: as they are
        return pool
    r = _finger_reach(pool, f)
    order = np.argsort(r)
    k = max(1, int(keep * len(pool)))
    return pool[order[:k]] if state == "C" else pool[order[-k:]]


def _spread_pool(open_rows: np.ndarray, min_deg: float = 20.0) -> np.ndarray:
    d_i, d_l = open_rows[:, 8] - open_rows[:, 5], open_rows[:, 20] - open_rows[:, 17]
    ang = np.degrees(np.abs(np.angle(np.exp(1j * (_angle(d_i) - _angle(d_l))))))
    keep = open_rows[ang >= min_deg]
    return keep if len(keep) else open_rows


def make_shape(name: str, n: int, pools: dict[int, np.ndarray], rng: np.random.Generator,
               params: EditParams | str = "train") -> np.ndarray:
    """``n`` hands of shape ``name`` in the hand-aligned frame: (n, 21, 2).

    Args:
        name: a key of :data:`SHAPES`.
        n: how many.
        pools: real landmark rows (any 2D unit) per class: 0 open, 1 fist, 2 pointer; bases and
            donors are drawn from them.
        rng: random generator.
        params: an :class:`EditParams` or a preset name (``"train"``, ``"test"``).
    """
    if name not in SHAPES:
        raise InputError(f"unknown hand shape {name!r}; expected one of {sorted(SHAPES)}")
    p = EDIT_PRESETS[params] if isinstance(params, str) else params
    missing = [c for c in (OPEN, FIST, POINTER) if c not in pools or len(pools[c]) == 0]
    if missing:
        raise InputError(f"hand shape pools need rows of classes 0, 1 and 2; missing {missing}")
    shape = SHAPES[name]
    q = {c: align_hand(np.asarray(pools[c], dtype=np.float64)) for c in (OPEN, FIST, POINTER)}
    donors = {"E": _spread_pool(q[OPEN]) if shape.spread else q[OPEN], "C": q[FIST], "P": q[POINTER]}
    base_cls = rng.integers(0, 3, n)
    out = np.empty((n, 21, 2))
    for c in (OPEN, FIST, POINTER):
        m = base_cls == c
        out[m] = _pick(q[c], int(m.sum()), rng)
    for f, state in enumerate(shape.fingers):
        if state == "F":  # flat-hand thumb: flexed into the palm, or a real tucked fist thumb
            flex = np.full(n, p.flat_thumb == "flex") if p.flat_thumb != "mix" else rng.random(n) < 0.5
            tucked = q[FIST][np.linalg.norm(q[FIST][:, 4] - q[FIST][:, 5], axis=1) < 0.6]
            tucked = tucked if len(tucked) else q[FIST]
            donor = np.where(flex[:, None, None], _pick(donors["E"], n, rng), _pick(tucked, n, rng))
            _set_finger(out, f, donor, np.ones(n), p, rng)
            if flex.any():
                sub = out[flex]
                _flex_thumb(sub, rng, p.flex)
                out[flex] = sub
            continue
        if state == "H":
            ext = _clean(donors["P"] if f == 1 and not shape.touch else donors["E"], f, "E")
            half = np.empty((n, 21, 2))
            a, b = _pick(ext, n, rng), _pick(_clean(donors["C"], f, "C"), n, rng)
            t = rng.uniform(*p.half, n)[:, None, None]
            half[:] = a * (1 - t) + b * t
            _set_finger(out, f, half, np.ones(n), p, rng)
            continue
        _set_finger(out, f, _pick(_clean(donors[state], f, state), n, rng), rng.uniform(*p.blend, n), p, rng)
    if shape.together:
        _close_onto(out, shape.together, 2, rng.uniform(*p.together, n))
    if shape.thumb_deg is not None:
        lo, hi = shape.thumb_deg
        _abduct_thumb(out, rng.uniform(lo + p.thumb_margin_deg, hi - p.thumb_margin_deg, n))
    if shape.touch:
        _touch(out, rng)
    if shape.toward_camera:
        # a straight index seen nearly end-on: its bones shorten in the image, and the shorter
        # it looks the more its image direction is free of the palm's
        short = rng.uniform(*p.foreshorten, n)
        turn = np.radians(rng.uniform(-1, 1, n) * np.minimum(180.0, 260.0 * (1 - short)))
        rel = _rot(out[:, 6:9] - out[:, 5:6], turn) * short[:, None, None]
        out[:, 6:9] = out[:, 5:6] + rel
    if shape.rotate_deg:
        out = _rot(out, np.full(n, np.radians(shape.rotate_deg)))
    return out


def tilt(q: np.ndarray, rng: np.random.Generator, max_deg: float = 50.0) -> np.ndarray:
    """The hand turned out of the image plane (orthographic): squeezed along a random axis.

    Args:
        q: (N, 21, 2) landmarks.
        rng: random generator; the tilt is uniform in 0..``max_deg``.
    """
    n = len(q)
    axis = rng.uniform(0, np.pi, n)
    c = np.cos(np.radians(rng.uniform(0, max_deg, n)))
    u = np.stack([np.cos(axis), np.sin(axis)], axis=1)[:, None, :]
    along = (q * u).sum(-1, keepdims=True)
    return np.asarray(q - (1 - c)[:, None, None] * along * u)


def close_fingers(lm: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Flat hands from open ones: fingers closed onto the middle finger, thumb flexed.

    Args:
        lm: (N, 21, 2) open-hand landmarks (any 2D unit).
        rng: random generator (how far each finger closes, 75-100%).

    Returns:
        (N, 21, 2) in the hand-aligned frame.
    """
    out = align_hand(np.asarray(lm, dtype=np.float64))
    _close_onto(out, (1, 3, 4), 2, rng.uniform(0.75, 1.0, len(out)))
    _flex_thumb(out, rng)
    return out
