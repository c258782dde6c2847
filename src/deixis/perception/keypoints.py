"""deixis' names for body keypoints and hand landmarks (each detector backend maps to these).

Body keypoints (:data:`BODY_KEYPOINTS`), in the person's own left/right (not the image's):
``nose, left_eye_inner, left_eye, left_eye_outer, right_eye_inner, right_eye, right_eye_outer,
left_ear, right_ear, mouth_left, mouth_right, left_shoulder, right_shoulder, left_elbow,
right_elbow, left_wrist, right_wrist, left_pinky, right_pinky, left_index, right_index,
left_thumb, right_thumb, left_hip, right_hip, left_knee, right_knee, left_ankle, right_ankle,
left_heel, right_heel, left_foot_index, right_foot_index`` (BlazePose's 33, in its order).

Hand landmarks (:data:`HAND_LANDMARKS`), 21 per hand: ``wrist``, then per finger (thumb, index,
middle, ring, pinky) four joints from the palm out: thumb ``cmc, mcp, ip, tip``; the other
fingers ``mcp, pip, dip, tip`` (MediaPipe Hands' order), e.g. ``index_mcp``, ``index_tip``.
"""

from __future__ import annotations

__all__ = ["BODY_KEYPOINTS", "HAND_EDGES", "HAND_LANDMARKS", "BODY_EDGES", "hand_index"]

BODY_KEYPOINTS: tuple[str, ...] = (
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye",
    "right_eye_outer", "left_ear", "right_ear", "mouth_left", "mouth_right", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_pinky",
    "right_pinky", "left_index", "right_index", "left_thumb", "right_thumb", "left_hip",
    "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle", "left_heel",
    "right_heel", "left_foot_index", "right_foot_index",
)

HAND_LANDMARKS: tuple[str, ...] = (
    "wrist",
    "thumb_cmc", "thumb_mcp", "thumb_ip", "thumb_tip",
    "index_mcp", "index_pip", "index_dip", "index_tip",
    "middle_mcp", "middle_pip", "middle_dip", "middle_tip",
    "ring_mcp", "ring_pip", "ring_dip", "ring_tip",
    "pinky_mcp", "pinky_pip", "pinky_dip", "pinky_tip",
)

HAND_EDGES: tuple[tuple[int, int], ...] = (
    (0, 1), (1, 2), (2, 3), (3, 4), (0, 5), (5, 6), (6, 7), (7, 8), (5, 9), (9, 10), (10, 11),
    (11, 12), (9, 13), (13, 14), (14, 15), (15, 16), (13, 17), (0, 17), (17, 18), (18, 19), (19, 20),
)

BODY_EDGES: tuple[tuple[str, str], ...] = (
    ("left_shoulder", "right_shoulder"), ("left_shoulder", "left_elbow"),
    ("left_elbow", "left_wrist"), ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"),
    ("left_shoulder", "left_hip"), ("right_shoulder", "right_hip"), ("left_hip", "right_hip"),
    ("left_hip", "left_knee"), ("left_knee", "left_ankle"), ("right_hip", "right_knee"),
    ("right_knee", "right_ankle"), ("nose", "left_eye"), ("nose", "right_eye"),
)


def hand_index(name: str) -> int:
    """Index of a hand landmark name (``"index_tip"`` -> 8)."""
    try:
        return HAND_LANDMARKS.index(name)
    except ValueError:
        raise ValueError(f"unknown hand landmark {name!r}; expected one of {HAND_LANDMARKS}") from None
