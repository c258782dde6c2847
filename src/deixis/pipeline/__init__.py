"""The streaming pipeline: frames to pointing rays, targets and episode events."""

from deixis.pipeline.config import PipelineConfig, load_config
from deixis.pipeline.files import pipeline_from_config
from deixis.pipeline.pipeline import Pipeline
from deixis.pipeline.types import EpisodeRecord, Event, FrameResult, Heartbeat, PointingRay

__all__ = ["EpisodeRecord", "Event", "FrameResult", "Heartbeat", "Pipeline", "PipelineConfig", "PointingRay",
           "load_config", "pipeline_from_config"]
