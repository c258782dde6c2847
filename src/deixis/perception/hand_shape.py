"""Hand-shape features of 21 hand landmarks: a hand-aligned frame and per-finger joint angles.

The landmarks are first put in a hand-aligned frame (wrist at the origin, wrist -> middle
knuckle along -y, scaled by that length, mirrored so the index knuckle is on the +x side of the
little finger's), so nothing depends on the hand's in-plane rotation, size or handedness. Then
per finger (thumb, index, middle, ring, little):

- the three joint angles along the chain wrist -> base -> ... -> tip (cosine and sine of the
  signed angle between consecutive bones): how bent each joint is;
- extension: the tip's distance from the wrist over the base knuckle's;
- straightness: base-to-tip distance over the summed bone lengths (1 = straight);
- the direction of base -> tip in the hand frame (spread between fingers);

and the thumb tip's distances to the index tip, index knuckle, index middle joint and middle
knuckle (pinch, OK sign, thumb tucked or along the fingers). The aligned coordinates themselves
are left out: on a held-out block of the capture they made the classifier worse (they carry
how the palm happens to be turned, which drifts during a recording).

Feature set ``"v3"`` adds the same per-finger features computed in the palm's affine frame
(:func:`palm_frame`: wrist, index and little-finger knuckles mapped onto a canonical triangle),
which also undoes the compression of a palm turned out of the image plane. In the recipe's
blocked cross-validation it tied with ``"v2"`` (within seed noise). Feature set ``"v4"`` adds to
``"v2"`` the spread between neighbouring fingers (the signed angle between their base -> tip
directions and the distance between their tips); with 128 hidden units it led that
cross-validation by less than the seed noise and called resting hands on the real RGB-D
recording pointing (see the README), so the shipped model uses ``"v2"`` (``hand_features``'
default; the classifier uses its model's set).

The training data of the shipped model are 2D image landmarks of hands that mostly face the
camera, so the features are computed on 2D landmarks. Where the backend gives 3D world landmarks
(MediaPipe does), :func:`frontal_from_world` can first turn the 3D hand so that its palm faces
the camera and project it: a hand seen from the side then looks as it would from the front (the
classifier's ``use_world`` option; off by default, see its docstring).

Example:
    >>> hand_features(np.zeros((21, 2))).shape  # doctest: +SKIP
    (1, 54)
"""

from __future__ import annotations

import numpy as np

from deixis.errors import InputError

__all__ = ["FEATURE_SETS", "FINGERS", "FINGER_NAMES", "N_FEATURES", "SQUEEZE_AXES_DEG", "align_hand",
           "frontal_from_world", "hand_features", "palm_frame", "squeezed_views"]

WRIST, THUMB_MCP, INDEX_MCP, MIDDLE_MCP, PINKY_MCP = 0, 2, 5, 9, 17
FINGER_NAMES = ("thumb", "index", "middle", "ring", "little")
#: landmark indices of each finger from its base joint to its tip (MediaPipe's order)
FINGERS: tuple[tuple[int, int, int, int], ...] = (
    (1, 2, 3, 4), (5, 6, 7, 8), (9, 10, 11, 12), (13, 14, 15, 16), (17, 18, 19, 20),
)
_PER_FRAME = 5 * 6 + 5 + 5 + 5 * 2 + 4
#: feature sets: ``"v2"`` the hand-aligned frame only; ``"v3"`` also the palm's affine frame;
#: ``"v4"`` v2 and the spread between neighbouring fingers
_SPREAD = 8
FEATURE_SETS = {"v2": _PER_FRAME, "v3": 2 * _PER_FRAME, "v4": _PER_FRAME + _SPREAD}
N_FEATURES = FEATURE_SETS["v2"]
#: where :func:`palm_frame` puts the index and little-finger knuckles (the wrist at the origin):
#: their median places in the hand-aligned frame over the real rows
PALM_INDEX, PALM_PINKY = (0.27, -1.03), (-0.45, -0.71)
#: the in-hand axes (degrees from the hand frame's x axis, across the palm) of :func:`squeezed_views`
SQUEEZE_AXES_DEG = (0.0, 45.0, 90.0, 135.0)


def align_hand(lm: np.ndarray) -> np.ndarray:
    """(N, 21, 2) landmarks into the hand-aligned frame (see the module docstring)."""
    p = lm - lm[:, WRIST : WRIST + 1]
    up = p[:, MIDDLE_MCP]
    scale = np.linalg.norm(up, axis=1)
    scale = np.where(scale > 1e-9, scale, 1.0)
    u = up / scale[:, None]
    # rotate so that the wrist -> middle knuckle vector points along -y (image "up")
    cos, sin = -u[:, 1], -u[:, 0]
    x = p[..., 0] * cos[:, None] - p[..., 1] * sin[:, None]
    y = p[..., 0] * sin[:, None] + p[..., 1] * cos[:, None]
    q = np.stack([x, y], axis=-1) / scale[:, None, None]
    # mirror so the index knuckle is on the +x side of the pinky knuckle (left = right hands)
    flip = np.where(q[:, INDEX_MCP, 0] < q[:, PINKY_MCP, 0], -1.0, 1.0)
    q[..., 0] *= flip[:, None]
    return q


def squeezed_views(lm: np.ndarray, squeeze_deg: float,
                   axes_deg: tuple[float, ...] = SQUEEZE_AXES_DEG) -> np.ndarray:
    """(1 + A, N, 21, 2): the hands in the hand-aligned frame, then the same squeezed by
    cos(``squeeze_deg``) along each of the ``A`` axes ``axes_deg`` of that frame: views of the hand
    turned out of the image plane by ``squeeze_deg`` about each axis' normal (orthographic).

    A classifier that averages its answer over these views is less sensitive to how far the
    hand happens to be turned (the features already ignore in-plane rotation and scale; a
    stretch is a squeeze along the normal axis up to scale, so squeezes alone suffice).
    """
    if not 0.0 <= squeeze_deg < 90.0:
        raise InputError(f"squeeze_deg must be in [0, 90) degrees, got {squeeze_deg}")
    q = align_hand(np.asarray(lm, dtype=np.float64))
    a = np.radians(np.asarray(axes_deg, dtype=np.float64))
    u = np.stack([np.cos(a), np.sin(a)], axis=1)  # (A, 2)
    # I + (cos - 1) u u^T per axis (symmetric): squeeze along u, keep its normal
    m = np.eye(2) + (np.cos(np.radians(squeeze_deg)) - 1.0) * u[:, :, None] * u[:, None, :]
    return np.concatenate([q[None], np.einsum("nkj,aji->anki", q, m)])


def palm_frame(lm: np.ndarray, min_ratio: float = 0.25) -> np.ndarray:
    """(N, 21, 2) landmarks in the palm's affine frame: the wrist, index knuckle and little-finger
    knuckle mapped onto a canonical palm triangle (:data:`PALM_INDEX`, :data:`PALM_PINKY`).

    A planar palm turned out of the image plane is, in the image, an affine (orthographic)
    image of the frontal one, so this undoes in-plane rotation, scale, handedness and most of a
    3D turn of the palm (not of fingers bent out of the palm's plane). A palm seen nearly
    edge-on would be stretched without bound: the map's smaller singular value is kept at least
    ``min_ratio`` of the larger one.
    """
    p = lm - lm[:, WRIST : WRIST + 1]
    a = np.stack([p[:, INDEX_MCP], p[:, PINKY_MCP]], axis=2)  # (N, 2, 2): columns index, pinky
    c = np.array([PALM_INDEX, PALM_PINKY], dtype=np.float64).T  # (2, 2)
    u, sv, vt = np.linalg.svd(a)
    sv = np.maximum(sv, min_ratio * sv[:, :1] + 1e-12)
    inv = np.transpose(vt, (0, 2, 1)) @ (np.transpose(u, (0, 2, 1)) / sv[:, :, None])  # clamped a^-1
    m = c[None] @ inv  # (N, 2, 2): image -> canonical palm
    return np.asarray(np.einsum("nij,nkj->nki", m, p))


def frontal_from_world(world: np.ndarray) -> np.ndarray | None:
    """(21, 2) view of (21, 3) world landmarks with the palm facing the camera, or None.

    The palm plane is the one through the wrist and the index and little-finger knuckles; the
    view's "up" is wrist -> middle knuckle. None when the palm is degenerate (collinear joints,
    non-finite values).
    """
    w = np.asarray(world, dtype=np.float64)
    if w.shape != (21, 3) or not np.all(np.isfinite(w)):
        return None
    p = w - w[WRIST]
    normal = np.cross(p[INDEX_MCP], p[PINKY_MCP])
    up = p[MIDDLE_MCP]
    if np.linalg.norm(normal) < 1e-12 or np.linalg.norm(up) < 1e-9:
        return None
    normal /= np.linalg.norm(normal)
    up = up - (up @ normal) * normal
    if np.linalg.norm(up) < 1e-9:
        return None
    up /= np.linalg.norm(up)
    x = np.cross(up, normal)
    return np.stack([p @ x, -(p @ up)], axis=1)


def _norm(v: np.ndarray) -> np.ndarray:
    return np.asarray(np.linalg.norm(v, axis=-1))


def _finger_features(q: np.ndarray) -> np.ndarray:
    eps = 1e-6
    angles, ext, straight, direction = [], [], [], []
    for chain in FINGERS:
        pts = q[:, (WRIST, *chain)]  # (N, 5, 2): wrist, base, j1, j2, tip
        bones = np.diff(pts, axis=1)  # (N, 4, 2)
        a, b = bones[:, :-1], bones[:, 1:]
        cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
        dot = (a * b).sum(-1)
        ang = np.arctan2(cross, dot)  # (N, 3) signed joint angles
        angles += [np.cos(ang), np.sin(ang)]
        ext.append(_norm(pts[:, 4]) / (_norm(pts[:, 1]) + eps))
        seg = _norm(bones[:, 1:]).sum(axis=1)
        straight.append(_norm(pts[:, 4] - pts[:, 1]) / (seg + eps))
        d = pts[:, 4] - pts[:, 1]
        d = d / (_norm(d)[:, None] + eps)
        direction += [d[:, 0], d[:, 1]]
    tip = q[:, 4]
    thumb = [_norm(tip - q[:, j]) for j in (8, 5, 6, 9)]
    return np.concatenate([np.concatenate(angles, axis=1), np.stack(ext, 1), np.stack(straight, 1),
                           np.stack(direction, 1), np.stack(thumb, 1)], axis=1)


def _spread_features(q: np.ndarray) -> np.ndarray:
    """(N, 8): per pair of neighbouring fingers (thumb-index, index-middle, middle-ring,
    ring-little), the signed angle between their base -> tip directions (radians) and the
    distance between their tips (in the hand frame's unit)."""
    out = []
    for a, b in zip(FINGERS[:-1], FINGERS[1:], strict=True):
        da, db = q[:, a[3]] - q[:, a[0]], q[:, b[3]] - q[:, b[0]]
        cross = da[:, 0] * db[:, 1] - da[:, 1] * db[:, 0]
        out += [np.arctan2(cross, (da * db).sum(-1)), _norm(q[:, a[3]] - q[:, b[3]])]
    return np.stack(out, axis=1)


def hand_features(landmarks: np.ndarray, features: str = "v2") -> np.ndarray:
    """Features of (21, 2|3) or (N, 21, 2|3) landmarks (pixels or any unit): (N, ``FEATURE_SETS[features]``).

    Only ``x, y`` are used (see the module docstring). ``features``: ``"v2"`` (default, the
    shipped model's) the per-finger features in the hand-aligned frame; ``"v3"`` those and the
    same again in the palm's affine frame (:func:`palm_frame`); ``"v4"`` v2 and the spread
    between neighbouring fingers (their angle and tip distance). Raises ``InputError`` on other shapes
    or non-finite values.
    """
    if features not in FEATURE_SETS:
        raise InputError(f"unknown hand feature set {features!r}; expected one of {sorted(FEATURE_SETS)}")
    lm = np.asarray(landmarks, dtype=np.float64)
    if lm.ndim == 2:
        lm = lm[None]
    if lm.ndim != 3 or lm.shape[1] != 21 or lm.shape[2] not in (2, 3):
        raise InputError(f"hand landmarks must have shape (21, 2) or (N, 21, 2), got {lm.shape}")
    if not np.all(np.isfinite(lm)):
        raise InputError("hand landmarks must be finite")
    xy = lm[..., :2]
    q = align_hand(xy)
    f = _finger_features(q)
    if features == "v4":
        return np.concatenate([f, _spread_features(q)], axis=1)
    return f if features == "v2" else np.concatenate([f, _finger_features(palm_frame(xy))], axis=1)
