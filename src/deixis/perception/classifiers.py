"""Gesture classifiers by name: ``landmarks`` (:class:`deixis.perception.gesture.LandmarkGestureClassifier`)
and ``cnn`` (:class:`deixis.perception.gesture_cnn.CnnGestureClassifier`), or any callable
``(image, hand) -> GestureResult``.

Example:
    >>> clf = get_gesture_classifier("landmarks")  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from deixis.errors import InputError
from deixis.perception.gesture import GestureFn, LandmarkGestureClassifier
from deixis.perception.gesture_cnn import CnnGestureClassifier

__all__ = ["GESTURE_CLASSIFIERS", "get_gesture_classifier"]

GESTURE_CLASSIFIERS: dict[str, Callable[..., GestureFn]] = {
    "landmarks": LandmarkGestureClassifier,
    "cnn": CnnGestureClassifier,
}


def get_gesture_classifier(spec: str | GestureFn = "landmarks", **kwargs: Any) -> GestureFn:
    """A gesture classifier by name (``landmarks``, ``cnn``) or a callable as given."""
    if callable(spec) and not isinstance(spec, str):
        return spec
    try:
        factory = GESTURE_CLASSIFIERS[spec]
    except KeyError:
        raise InputError(f"unknown gesture classifier {spec!r}; expected one of "
                         f"{sorted(GESTURE_CLASSIFIERS)} or a callable") from None
    return factory(**kwargs)
