"""The second system's experiments (E1, E2) on simulated pointing trials."""

from deixis.experiments.run import SKELETON_MODELS, episode_ray, run_experiment
from deixis.experiments.simulate import (
           Layout,
           Subject,
           Trial,
           e1_layout,
           e2_layout,
           simulate_trials,
)

__all__ = ["SKELETON_MODELS", "Layout", "Subject", "Trial", "e1_layout", "e2_layout", "episode_ray",
           "run_experiment", "simulate_trials"]
