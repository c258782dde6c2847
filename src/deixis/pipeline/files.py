"""The pipeline built from the files a configuration names.

:class:`deixis.pipeline.Pipeline` takes a :class:`deixis.targets.Scene` and calibration profiles
as objects and reads no files; a configuration (``pipeline.yaml``, ``deixis run --scene``) names
them by path. :func:`pipeline_from_config` reads them (:mod:`deixis.io.scenes`,
:mod:`deixis.io.profiles`) and builds the pipeline.

Example:
    >>> pipe = pipeline_from_config(load_config("pipeline.yaml"))  # doctest: +SKIP
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from deixis.pipeline.config import PipelineConfig
from deixis.pipeline.pipeline import Pipeline

if TYPE_CHECKING:
    from deixis.calibration import CalibrationProfile
    from deixis.perception import Detector
    from deixis.perception.gesture import GestureFn
    from deixis.targets import Scene

__all__ = ["config_inputs", "pipeline_from_config"]


def config_inputs(config: PipelineConfig) -> tuple[Scene | None, dict[str, CalibrationProfile] | None]:
    """The scene and the calibration profiles ``config`` names (None where it names none)."""
    from deixis.io.profiles import load_profiles
    from deixis.io.scenes import load_scene

    scene = load_scene(config.scene) if config.scene else None
    profiles = load_profiles(config.calibration) if config.calibration else None
    return scene, profiles


def pipeline_from_config(config: PipelineConfig, *, detector: Detector | None = None,
                         classifier: GestureFn | None = None) -> Pipeline:
    """A :class:`Pipeline` with the scene and profiles ``config`` names read from their files."""
    scene, profiles = config_inputs(config)
    return Pipeline(config, detector=detector, classifier=classifier, scene=scene, profiles=profiles)
