"""The streaming pipeline: frames to pointing rays, targets and episode events."""

from deixis.pipeline.config import PipelineConfig, load_config
from deixis.pipeline.pipeline import Pipeline
from deixis.pipeline.types import Event, FrameResult, PointingRay

__all__ = ["Event", "FrameResult", "Pipeline", "PipelineConfig", "PointingRay", "load_config"]
