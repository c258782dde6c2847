"""Outputs: event logs, ROS 2 bags, Foxglove (live and MCAP), overlay images."""

from deixis.outputs.base import Sink

__all__ = ["Sink"]
