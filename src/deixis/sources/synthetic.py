"""A synthetic sequence source: people pointing at scene targets over time, rendered frame by
frame by :mod:`deixis.synth`, with ground truth.

Each person follows a schedule of pointing gestures: the arm rises (20% of the gesture),
holds pointing at the target (the eye, the fingertip and the target aligned; small tremor) and
lowers (20%), with rests in between. Items carry the generator's boxes and keypoints as
detections (a detector trained on real images finds nothing in these renders) and the truth in
``meta["truth"]``: per pointing arm its target and phase.

Example:
    >>> src = SyntheticSequenceSource(demo_scene(), frames=60)  # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from deixis.camera import Camera, Intrinsics
from deixis.frame import RGBDFrame
from deixis.perception.gesture import GestureResult
from deixis.perception.types import Detections, HandDetection, PersonDetection
from deixis.sources.base import FrameSource, SourceItem
from deixis.synth.body import PointingArm, build_person, rotate
from deixis.synth.scene import PersonSpec, SceneSpec, camera_pose, render
from deixis.synth.sensor import SensorArtefacts
from deixis.targets import Scene, scene_from_dict

__all__ = ["Gesture", "SyntheticSequenceSource", "demo_scene"]


def demo_scene() -> Scene:
    """A room: a wall 4 m ahead of the person with three panels, a ceiling with two, a cup."""
    return scene_from_dict({
        "planes": [{"name": "wall", "point": [-1.0, 0, 0], "normal": [1, 0, 0]},
                   {"name": "ceiling", "point": [0, 0, 2.7], "normal": [0, 0, -1]}],
        "targets": [{"id": "W1", "plane": "wall", "center": [-1.0, 1.2, 1.5], "size": [0.7, 0.7]},
                    {"id": "W2", "plane": "wall", "center": [-1.0, 0.0, 1.5], "size": [0.7, 0.7]},
                    {"id": "W3", "plane": "wall", "center": [-1.0, -1.2, 1.5], "size": [0.7, 0.7]},
                    {"id": "C1", "plane": "ceiling", "center": [1.0, 1.0, 2.7], "size": [0.7, 0.7]},
                    {"id": "C2", "plane": "ceiling", "center": [1.0, -1.0, 2.7], "size": [0.7, 0.7]},
                    {"id": "cup", "center": [1.4, -0.8, 0.0]}],
    }, "demo scene")


@dataclass(frozen=True)
class Gesture:
    """One pointing gesture: who, which arm, at what, from which frame, for how many."""

    person: int
    arm: str
    target: str
    start: int
    frames: int


class SyntheticSequenceSource(FrameSource):
    """Rendered frames of people pointing at ``scene``'s targets (see the module docstring).

    Args:
        scene: the targets people point at (world frame).
        frames: sequence length.
        people: (x, y) floor positions of the people, all facing the wall (-x) side by side.
        gestures: the schedule; default: each person points at targets in turn (both arms
            alternately when ``both_hands``), 40-frame gestures with 15-frame rests.
        camera_xy, camera_height_m: the robot camera, looking at the people.
        fps: frame rate of the timestamps.
        seed: noise seed.
        noise: sensor artefacts (``False`` for ideal depth).
    """

    name = "synth"

    def __init__(self, scene: Scene | None = None, frames: int = 120, *,
                 people: list[tuple[float, float]] | None = None, gestures: list[Gesture] | None = None,
                 camera_xy: tuple[float, float] = (-0.8, 0.0), camera_height_m: float = 0.9,
                 fps: float = 30.0, seed: int = 0, noise: bool = True, both_hands: bool = False,
                 gesture_frames: int = 40, rest_frames: int = 15, start: int = 0) -> None:
        self.scene = scene or demo_scene()
        self.frames = int(frames)
        self.start = int(start)
        self.people = people or [(2.2, 0.0)]
        self.fps = fps
        self.seed = seed
        self.noise = noise
        ids = [t.id for t in self.scene.targets]
        if gestures is None:
            gestures = []
            for p in range(len(self.people)):
                start, k = 5 + 7 * p, p
                while start + gesture_frames <= self.frames:
                    arm = ("right", "left")[k % 2] if both_hands else "right"
                    gestures.append(Gesture(p, arm, ids[k % len(ids)], start, gesture_frames))
                    start += gesture_frames + rest_frames
                    k += 1
        self.gestures = gestures
        cx, cy = camera_xy
        mid = np.mean(np.array(self.people), axis=0)
        yaw = math.degrees(math.atan2(mid[1] - cy, mid[0] - cx))
        dist = float(np.hypot(mid[0] - cx, mid[1] - cy))
        pitch = math.degrees(math.atan2(1.1 - camera_height_m, dist))
        self.camera = Camera(Intrinsics(525.0, 525.0, 319.5, 239.5, 640, 480),
                             cam2world=camera_pose(camera_height_m, pitch_deg=pitch, x_m=cx, y_m=cy, yaw_deg=yaw))

    @property
    def length(self) -> int:
        return self.frames - self.start

    def _arm(self, pid: int, arm: str, target: str, phase: float, rng: np.random.Generator) -> PointingArm:
        px, py = self.people[pid]
        probe = build_person(pid, np.array([px, py]), math.pi, {})
        eye = probe.keypoints[f"{arm}_eye"]
        shoulder = probe.keypoints[f"{arm}_shoulder"]
        u = self.scene.target(target).center - eye
        u /= np.linalg.norm(u)
        side = np.cross(u, np.array([0.0, 0, 1]))
        side /= max(np.linalg.norm(side), 1e-9)
        a = min(phase / 0.2, 1.0, (1.0 - phase) / 0.2)  # rise, hold, lower
        aim = rotate(u, side, -(1.0 - a) * math.radians(60)) if a < 1 else u
        aim = rotate(aim, rng.normal(size=3), math.radians(0.4))  # tremor
        oc = eye - shoulder
        b = float(oc @ aim)
        s = -b + math.sqrt(max(b * b - (float(oc @ oc) - 0.72**2), 0.0))
        return PointingArm(direction=aim, form="one_finger", fingertip_target=eye + s * aim, roll_deg=-80.0)

    def truth_at(self, index: int) -> list[dict[str, Any]]:
        """The pointing arms at a frame: person, arm, target, phase (0..1)."""
        out = []
        for g in self.gestures:
            if g.start <= index < g.start + g.frames:
                out.append({"person": g.person, "arm": g.arm, "target": g.target,
                            "phase": (index - g.start) / g.frames})
        return out

    def __iter__(self) -> Iterator[SourceItem]:
        for i in range(self.start, self.frames):
            rng = np.random.default_rng([self.seed, i])
            truth = self.truth_at(i)
            specs = []
            for pid, (px, py) in enumerate(self.people):
                arms = {t["arm"]: self._arm(pid, t["arm"], t["target"], t["phase"], rng)
                        for t in truth if t["person"] == pid}
                specs.append(PersonSpec(pid, np.array([px, py]), math.pi, arms))
            spec = SceneSpec(camera=self.camera, people=tuple(specs), wall_x_m=6.0,
                             artefacts=SensorArtefacts(), noise_seed=int(rng.integers(2**31)),
                             timestamp=i / self.fps)
            s = render(spec, noise=self.noise)
            frame = RGBDFrame(s.frame.color, s.frame.depth, self.camera, i / self.fps, str(i))
            hands, gestures, people = [], [], []
            for p in s.truth.people:
                if p.box is None:
                    continue
                kp = {k: v for k, v in p.keypoints_px.items() if p.keypoints_visible.get(k)}
                people.append(PersonDetection(p.box, 1.0, kp, {k: 1.0 for k in kp}))
            for h in s.truth.hands:
                if h.hand_box is None or h.visible_pixels < 20:
                    continue
                pi = next((k for k, p in enumerate(s.truth.people) if p.person == h.person and p.box is not None), None)
                hands.append(HandDetection(h.hand_box, 1.0, h.arm, person=pi))
                gestures.append(GestureResult("pointing", 1.0))
            det = Detections(tuple(hands), tuple(people))
            yield SourceItem(i, i / self.fps, frame, detections=det, gestures=tuple(gestures),
                             meta={"truth": truth, "hands_truth": s.truth.hands})
