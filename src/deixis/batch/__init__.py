"""Batch work over many recordings: a local process pool or a Ray cluster."""

from deixis.batch.engine import ENGINES, map_tasks
from deixis.batch.recordings import open_source, process_recording, run_batch

__all__ = ["ENGINES", "map_tasks", "open_source", "process_recording", "run_batch"]
