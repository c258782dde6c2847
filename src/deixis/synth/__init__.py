"""Synthetic RGB-D scenes of people pointing, with exact ground truth."""

from deixis.synth.body import HAND_FORMS, KEYPOINT_NAMES, PointingArm, build_person
from deixis.synth.scene import (
    BANDS,
    HandTruth,
    PersonTruth,
    SceneSpec,
    SynthSample,
    SynthTruth,
    camera_pose,
    distance_band,
    render,
    render_pointing_scene,
    sample_scene,
)
from deixis.synth.sensor import SensorArtefacts, apply_depth_noise

__all__ = [
    "BANDS",
    "HAND_FORMS",
    "KEYPOINT_NAMES",
    "HandTruth",
    "PersonTruth",
    "PointingArm",
    "SceneSpec",
    "SensorArtefacts",
    "SynthSample",
    "SynthTruth",
    "apply_depth_noise",
    "build_person",
    "camera_pose",
    "distance_band",
    "render",
    "render_pointing_scene",
    "sample_scene",
]
