"""Visualisation: overlays on colour images (plots live in deixis.evaluation.plots)."""

from deixis.viz.overlay import draw_box, draw_direction, draw_landmarks

__all__ = ["draw_box", "draw_direction", "draw_landmarks"]
