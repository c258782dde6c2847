"""Pipeline configuration: a YAML file, overridable from the command line.

Example ``pipeline.yaml`` (every key optional)::

    detector: mediapipe          # mediapipe | onnx | darknet | truth (the source's annotations)
    detector_options: {}         # e.g. {model: hands.onnx, config: hands.yaml}
    gesture: landmarks           # landmarks | cnn | truth
    gesture_model: null          # a model file for the classifier
    method: null                 # hand direction method (default keypoint_refined)
    ray_models: [fused, shoulder_wrist, hand_geometry, index_finger]
                                 # any of hand_geometry, index_finger, shoulder_wrist, elbow_wrist,
                                 # head_wrist, eye_fingertip, wrist_fingertip, fused
    primary_ray: null            # the ray that makes episodes (default: the first of ray_models)
    arm_decision: kinematics     # kinematics (3D arm over time, the hand's gesture as evidence;
                                 # needs the pose model) | gesture (the hand's gesture alone)
    scene: null                  # scene YAML (planes, targets)
    calibration: null            # calibration profiles (JSON)
    smoothing: {min_cutoff_hz: 1.0, beta: 0.5}   # One Euro on running directions; null: off
    max_gap: 3                   # non-pointing frames tolerated inside an episode
    min_frames: 3                # frames before an episode starts
    max_elbow_angle_deg: 30
    heartbeat_every: 1           # a heartbeat event every N frames
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from deixis.direction.registry import DIRECTION_METHODS
from deixis.direction.skeleton import RAY_MODELS
from deixis.errors import InputError
from deixis.io.structured import parse_structured, read_text

__all__ = ["PipelineConfig", "load_config"]

RAY_MODEL_NAMES = RAY_MODELS  # one registry: deixis.direction.skeleton


@dataclass(frozen=True)
class PipelineConfig:
    detector: str = "mediapipe"
    detector_options: dict[str, Any] = field(default_factory=dict)
    gesture: str = "landmarks"
    gesture_model: str | None = None
    method: str | None = None
    ray_models: tuple[str, ...] = ("fused", "shoulder_wrist", "hand_geometry", "index_finger")
    primary_ray: str | None = None
    scene: str | None = None
    calibration: str | None = None
    smoothing: dict[str, float] | None = field(default_factory=lambda: {"min_cutoff_hz": 1.0, "beta": 0.5})
    max_gap: int = 3
    min_frames: int = 3
    max_elbow_angle_deg: float = 30.0
    heartbeat_every: int = 1
    max_episode_frames: int = 900
    arm_decision: str = "kinematics"

    def __post_init__(self) -> None:
        _check_types(self)
        bad = sorted(set(self.ray_models) - set(RAY_MODEL_NAMES))
        if bad or not self.ray_models:
            raise InputError(f"pipeline config: ray_models must be a non-empty list of {list(RAY_MODEL_NAMES)}, "
                             f"got {list(self.ray_models)}")
        if self.primary_ray is not None and self.primary_ray not in self.ray_models:
            raise InputError(f"pipeline config: primary_ray {self.primary_ray!r} is not in ray_models {list(self.ray_models)}")
        if self.detector not in ("mediapipe", "onnx", "darknet", "truth"):
            raise InputError(f"pipeline config: detector must be mediapipe, onnx, darknet or truth, got {self.detector!r}")
        if self.arm_decision not in ("kinematics", "gesture"):
            raise InputError(f"pipeline config: arm_decision must be kinematics or gesture, got {self.arm_decision!r}")
        if self.gesture not in ("landmarks", "cnn", "truth"):
            raise InputError(f"pipeline config: gesture must be landmarks, cnn or truth, got {self.gesture!r}")
        if self.method is not None and self.method not in DIRECTION_METHODS:
            # checked here, not per hand: a typo would otherwise only drop every hand_geometry ray
            raise InputError(f"pipeline config: method must be one of {sorted(DIRECTION_METHODS)}, "
                             f"got {self.method!r}")
        for k in ("max_gap", "min_frames", "heartbeat_every", "max_episode_frames"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < (0 if k == "max_gap" else 1):
                raise InputError(f"pipeline config: {k} must be a whole number >= {0 if k == 'max_gap' else 1}, got {v!r}")

    @property
    def primary(self) -> str:
        return self.primary_ray or self.ray_models[0]

    @property
    def needs_pose(self) -> bool:
        return self.arm_decision == "kinematics" or any(m not in ("hand_geometry",) for m in self.ray_models)

    def override(self, **kw: Any) -> PipelineConfig:
        """A copy with the given (non-None) keys replaced."""
        kw = {k: (tuple(v) if k == "ray_models" and v is not None else v) for k, v in kw.items() if v is not None}
        return replace(self, **kw)


def _check_types(cfg: PipelineConfig) -> None:
    """Types and ranges of the keys that are used mid-run, checked at load (one line per key)."""
    import math

    from deixis.errors import shown

    def bad(key: str, expected: str) -> InputError:
        return InputError(f"pipeline config: {key} must be {expected}, got {shown(getattr(cfg, key))}")

    if not isinstance(cfg.ray_models, tuple | list) or not all(isinstance(m, str) for m in cfg.ray_models):
        raise bad("ray_models", f"a list of names from {list(RAY_MODEL_NAMES)}")
    for key in ("detector", "gesture"):
        if not isinstance(getattr(cfg, key), str):
            raise bad(key, "a name")
    for key in ("gesture_model", "method", "primary_ray", "scene", "calibration"):
        if getattr(cfg, key) is not None and not isinstance(getattr(cfg, key), str):
            raise bad(key, "a string or null")
    if not isinstance(cfg.detector_options, dict):
        raise bad("detector_options", "a mapping")
    a = cfg.max_elbow_angle_deg
    if isinstance(a, bool) or not isinstance(a, int | float) or not math.isfinite(a) or not 0 < a <= 180:
        raise bad("max_elbow_angle_deg", "a number of degrees in (0, 180]")
    sm = cfg.smoothing
    if sm is not None:
        if not isinstance(sm, dict) or sorted(set(sm) - {"min_cutoff_hz", "beta", "d_cutoff_hz"}):
            raise bad("smoothing", "null or a mapping {min_cutoff_hz, beta}")
        for k, v in sm.items():
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                raise InputError(f"pipeline config: smoothing.{k} must be a finite number >= 0, got {shown(v)}")


def load_config(path: str | Path | None) -> PipelineConfig:
    """Read a pipeline YAML (safe loading); unknown keys and bad values name the key and line."""
    if path is None:
        return PipelineConfig()
    p = Path(path)
    text = read_text(p, "pipeline config", allow_empty=True)
    data = parse_structured(text, f"pipeline config {p}", "yaml")
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError(f"pipeline config {p}: expected a mapping of keys")
    known = {f.name for f in fields(PipelineConfig)}
    unknown = sorted(set(data) - known)
    if unknown:
        line = next((i + 1 for i, ln in enumerate(text.splitlines()) if ln.split(":")[0].strip() == unknown[0]), None)
        raise InputError(f"pipeline config {p}{f' line {line}' if line else ''}: unknown key {unknown[0]!r}; "
                         f"expected {sorted(known)}")
    if "ray_models" in data:
        if not isinstance(data["ray_models"], list):
            raise InputError(f"pipeline config {p}: ray_models must be a list")
        data["ray_models"] = tuple(data["ray_models"])
    try:
        return PipelineConfig(**data)
    except InputError as exc:
        raise InputError(f"{p}: {exc}") from None
    except TypeError as exc:
        raise InputError(f"pipeline config {p}: {exc}") from None
