"""A real-colour RGB-D frame for end-to-end tests: a frame of the real hand video with a depth
image built from its reference 3D hand landmarks (so the colour is real, the depth consistent).

The hand stands ``z0`` metres from the camera, a wall 2.5 m behind; every hand or arm pixel (the
skin against the blue wall) takes the depth of the reference landmarks near it (inverse-distance
weighting of the three nearest in the image). The focal length is chosen so that image and
metric landmark distances agree. The true direction is index knuckle -> index tip of the 3D
reference (MediaPipe's world landmarks, camera-aligned).
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np

from deixis.camera import Camera, Intrinsics
from deixis.frame import RGBDFrame


@lru_cache(maxsize=2)
def _refs(tfjs: Path) -> tuple[np.ndarray, np.ndarray]:
    return (np.asarray(json.loads((tfjs / "asl_hand.full.json").read_text())),
            np.asarray(json.loads((tfjs / "asl_hand_3d.full.json").read_text())))


def hybrid_frames(tfjs: Path, count: int, z0: float = 0.9):
    """``hybrid_frame`` for frames 0..count-1, decoding the video once."""
    cap = cv2.VideoCapture(str(tfjs / "asl_hand.25fps.mp4"))
    try:
        for i in range(count):
            ok, bgr = cap.read()
            if not ok:
                return
            yield _build(tfjs, i, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), z0)
    finally:
        cap.release()


def hybrid_frame(tfjs: Path, index: int, z0: float = 0.9) -> tuple[RGBDFrame, np.ndarray]:
    cap = cv2.VideoCapture(str(tfjs / "asl_hand.25fps.mp4"))
    cap.set(cv2.CAP_PROP_POS_FRAMES, index)
    ok, bgr = cap.read()
    cap.release()
    return _build(tfjs, index, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), z0)


def _build(tfjs: Path, index: int, rgb: np.ndarray, z0: float) -> tuple[RGBDFrame, np.ndarray]:
    ref2_all, ref3_all = _refs(tfjs)
    ref2, ref3 = ref2_all[index], ref3_all[index]
    h, w = rgb.shape[:2]
    d2 = np.linalg.norm(ref2[:, None, :2] - ref2[None, :, :2], axis=2)
    d3 = np.linalg.norm(ref3[:, None, :2] - ref3[None, :, :2], axis=2)
    ok = d3 > 0.02
    fx = float(np.median(d2[ok] / d3[ok]) * z0)
    intr = Intrinsics(fx, fx, (w - 1) / 2, (h - 1) / 2, w, h)
    r, g, b = (rgb[..., k].astype(int) for k in range(3))
    skin = (r > b + 15) & (r > 60)
    skin = cv2.morphologyEx(skin.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0
    vs, us = np.nonzero(skin)
    dist = np.linalg.norm(np.c_[us, vs][:, None, :] - ref2[None, :, :2], axis=2)
    near = np.argsort(dist, axis=1)[:, :3]
    wts = 1.0 / (np.take_along_axis(dist, near, axis=1) + 1.0)
    zs = z0 + (ref3[near, 2] * wts).sum(axis=1) / wts.sum(axis=1)
    depth = np.full((h, w), 2.5, np.float32)
    depth[vs, us] = zs
    frame = RGBDFrame(rgb, depth, Camera(intr, depth_encoding="z"))
    d = ref3[8] - ref3[5]
    return frame, d / np.linalg.norm(d)
