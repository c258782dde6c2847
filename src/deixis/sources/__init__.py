"""Frame sources (one protocol, each adapter apart): image folders, the seed's data sets,
synthetic sequences, ROS bags, RealSense cameras and recordings."""

from deixis.sources.base import FrameSource, SourceItem

__all__ = ["FrameSource", "SourceItem"]
