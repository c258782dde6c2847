"""Spatial referencing: pointing rays over time -> episodes -> targets, with calibration.

- :mod:`deixis.referencing.core`: the core every chain calls (episode rays and their sigma, a
  ray resolved against a scene with a user's calibration, the rays of one arm);
- :mod:`deixis.referencing.skeletons`: the chain over 3D skeleton files (``deixis targets``,
  ``deixis calibrate``).
"""

from deixis.referencing.core import Resolved, assemble_rays, episode_ray, episode_sigma, resolve
from deixis.referencing.skeletons import EpisodeResult, calibrate_from_episodes, reference_episodes

__all__ = ["EpisodeResult", "Resolved", "assemble_rays", "calibrate_from_episodes", "episode_ray",
           "episode_sigma", "reference_episodes", "resolve"]
