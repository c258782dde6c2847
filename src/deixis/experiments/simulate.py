"""Simulated pointing trials for the thesis' experiment designs (E1, E2).

A kinematic pointing model: the person aligns the eye on the pointing side, the index fingertip
and the (aimed) target. The aim deviates from the true target by a per-person systematic bias
and a per-trial motor error; the fingertip sits on the eye-to-aim line at the person's reach
from the shoulder, and the arm is posed by two-link inverse kinematics (the synthetic body of
:mod:`deixis.synth.body`). Each trial is an episode of frames: the arm rises, holds (with
tremor) and lowers. A camera (the robot) observes the joints with realistic noise: keypoint
pixel noise across the viewing ray and the depth camera's axial noise along it, at each joint's
distance (RealSense D435 by default, as in the thesis). Optionally one frame per trial is
rendered by the synthetic generator, for the hand-geometry ray.

Example:
    >>> trials = simulate_trials(e1_layout(), n_iterations=1, seed=0)  # doctest: +SKIP
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from deixis.synth.body import PointingArm, build_person, rotate
from deixis.synth.scene import camera_pose
from deixis.targets import Scene, scene_from_dict

__all__ = ["Layout", "Subject", "Trial", "e1_layout", "e2_layout", "observe_joints", "simulate_trials"]

OBS_JOINTS = ("nose", "left_eye", "right_eye", "head", "left_shoulder", "right_shoulder", "left_elbow",
              "right_elbow", "left_wrist", "right_wrist", "left_index_tip", "right_index_tip")


@dataclass(frozen=True, eq=False)
class Layout:
    """An experiment's scene, the main and calibration targets and the observation positions."""

    name: str
    scene: Scene
    targets: tuple[str, ...]
    calibration_targets: tuple[str, ...]
    cameras: dict[str, np.ndarray]  # condition name -> cam2world
    conditions: dict[str, dict[str, Any]]  # condition name -> {"distance_m": .., "angle_deg": ..}


@dataclass(frozen=True)
class Subject:
    name: str
    scale: float
    bias_az_deg: float
    bias_el_deg: float
    motor_sigma_deg: float = 2.5
    reach: float = 0.72


@dataclass(frozen=True, eq=False)
class Trial:
    """One pointing trial: what the camera saw frame by frame, and the truth."""

    subject: str
    condition: str
    target: str
    calibration: bool
    iteration: int
    cam2world: np.ndarray
    times: np.ndarray
    joints: list[dict[str, np.ndarray]]  # observed (noisy) world joints per frame
    true_joints: dict[str, np.ndarray]
    person_spec: dict[str, Any] = field(default_factory=dict)


def _look_at(cam_pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    f = target - cam_pos
    yaw = math.degrees(math.atan2(f[1], f[0]))
    pitch = math.degrees(math.atan2(f[2], math.hypot(f[0], f[1])))
    return camera_pose(float(cam_pos[2]), pitch_deg=pitch, x_m=float(cam_pos[0]), y_m=float(cam_pos[1]),
                       yaw_deg=yaw)


def e1_layout(ceiling_m: float = 2.7) -> Layout:
    """E1: camera 0.7 m high, the person 3 m away; five 0.7 m panels on the ceiling and five on
    the wall the person faces (the thesis' Fig. 4-1; positions reconstructed, see the README)."""
    ys = [1.6, 0.8, 0.0, -0.8, -1.6]  # the person's left to right (the person faces +x)
    planes = [{"name": "ceiling", "point": [0, 0, ceiling_m], "normal": [0, 0, -1]},
              {"name": "wall", "point": [4.0, 0, 0], "normal": [-1, 0, 0]}]
    targets = [{"id": f"C{i + 1}", "plane": "ceiling", "center": [2.0, y, ceiling_m], "size": [0.7, 0.7]}
               for i, y in enumerate(ys)]
    targets += [{"id": f"W{i + 1}", "plane": "wall", "center": [4.0, y, 1.6], "size": [0.7, 0.7]}
                for i, y in enumerate(ys)]
    cal = [{"id": "CC1", "plane": "ceiling", "center": [1.2, 2.4, ceiling_m], "size": [0.7, 0.7]},
           {"id": "CC2", "plane": "ceiling", "center": [2.8, -2.4, ceiling_m], "size": [0.7, 0.7]},
           {"id": "CC3", "plane": "ceiling", "center": [2.8, 2.4, ceiling_m], "size": [0.7, 0.7]},
           {"id": "WC1", "plane": "wall", "center": [4.0, 2.4, 2.5], "size": [0.7, 0.7]},
           {"id": "WC2", "plane": "wall", "center": [4.0, -2.4, 0.8], "size": [0.7, 0.7]},
           {"id": "WC3", "plane": "wall", "center": [4.0, -2.4, 2.5], "size": [0.7, 0.7]}]
    scene = scene_from_dict({"planes": planes, "targets": targets + cal}, "E1 layout")
    cam = _look_at(np.array([3.0, 0.0, 0.7]), np.array([0.0, 0.0, 1.2]))
    return Layout("e1", scene, tuple(str(t["id"]) for t in targets), tuple(str(t["id"]) for t in cal),
                  {"front_3m": cam}, {"front_3m": {"distance_m": 3.0, "angle_deg": 0.0}})


def e2_layout(ceiling_m: float = 2.7) -> Layout:
    """E2: nine ceiling panels (C1-C3 far row, C7-C9 near row), the camera 1.22 m high at nine
    positions: 2, 3 and 4 m from the person at 0, 45 and 90 deg from its facing."""
    rows = {0: 3.0, 1: 2.2, 2: 1.4}  # distance ahead of the person
    cols = {0: 0.8, 1: 0.0, 2: -0.8}  # left to right
    targets = [{"id": f"C{r * 3 + c + 1}", "plane": "ceiling", "center": [rows[r], cols[c], ceiling_m],
                "size": [0.6, 0.6]} for r in range(3) for c in range(3)]
    cal = [{"id": f"CC{i + 1}", "plane": "ceiling", "center": [x, y, ceiling_m], "size": [0.6, 0.6]}
           for i, (x, y) in enumerate([(3.8, 1.6), (3.8, -1.6), (0.8, 1.6), (0.8, -1.6)])]
    scene = scene_from_dict({"planes": [{"name": "ceiling", "point": [0, 0, ceiling_m], "normal": [0, 0, -1]}],
                             "targets": targets + cal}, "E2 layout")
    cams, conds = {}, {}
    for d in (2.0, 3.0, 4.0):
        for a in (0.0, 45.0, 90.0):
            name = f"{int(d)}m_{int(a)}deg"
            pos = np.array([d * math.cos(math.radians(a)), -d * math.sin(math.radians(a)), 1.22])
            cams[name] = _look_at(pos, np.array([0.0, 0.0, 1.2]))
            conds[name] = {"distance_m": d, "angle_deg": a}
    return Layout("e2", scene, tuple(str(t["id"]) for t in targets), tuple(str(t["id"]) for t in cal), cams, conds)


def _pose(subject: Subject, aim_dir: np.ndarray, arm: str = "right") -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    probe = build_person(0, np.zeros(2), 0.0, {}, scale=subject.scale)
    eye = probe.keypoints[f"{arm}_eye"]
    shoulder = probe.keypoints[f"{arm}_shoulder"]
    # fingertip on the eye -> aim line at the reach from the shoulder: |eye + s u - S| = R
    u = aim_dir / np.linalg.norm(aim_dir)
    oc = eye - shoulder
    b = float(oc @ u)
    c = float(oc @ oc) - (subject.reach * subject.scale) ** 2
    s = -b + math.sqrt(max(b * b - c, 0.0))
    tip = eye + s * u
    goal = tip.copy()
    for _ in range(3):  # the built hand's tip differs from the wrist model's: correct twice
        spec = PointingArm(direction=u, form="one_finger", fingertip_target=goal, roll_deg=-80.0)
        person = build_person(0, np.zeros(2), 0.0, {arm: spec}, scale=subject.scale)
        goal = goal + (tip - person.keypoints[f"{arm}_index_tip"])
    return person.keypoints, {"arm": arm, "spec": spec, "scale": subject.scale}


def observe_joints(joints: dict[str, np.ndarray], cam2world: np.ndarray, rng: np.random.Generator, *,
                   noise_model: str = "realsense_d4xx", pixel_sigma: float = 5.0, focal_px: float = 615.0,
                   noise_scale: float = 1.0, outlier_per_m: float = 0.02) -> dict[str, np.ndarray]:
    """Joints as a depth camera at ``cam2world`` measures them: keypoint pixel noise across the
    ray, the camera's depth noise along it, and depth outliers (a keypoint patch that reads the
    body or the background behind the joint, 0.1-0.5 m deeper) with probability
    ``outlier_per_m`` per metre of distance."""
    from deixis.noise import get_noise_model

    model = get_noise_model(noise_model)
    w2c = np.linalg.inv(cam2world)
    out = {}
    for name, p in joints.items():
        if name not in OBS_JOINTS:
            continue
        q = w2c[:3, :3] @ p + w2c[:3, 3]
        z = max(float(q[2]), 0.2)
        ray = q / np.linalg.norm(q)
        sig_ax = float(model.sigma(np.array([z]))[0]) * noise_scale
        sig_lat = pixel_sigma * z / focal_px * noise_scale
        e = rng.normal(0, sig_lat, 3)
        e -= (e @ ray) * ray
        e += ray * rng.normal(0, sig_ax)
        if noise_scale > 0 and rng.random() < outlier_per_m * z:
            e += ray * rng.uniform(0.1, 0.5)
        qn = q + e
        out[name] = cam2world[:3, :3] @ qn + cam2world[:3, 3]
    return out


def simulate_trials(layout: Layout, subjects: list[Subject] | None = None, *, n_iterations: int = 15,
                    n_calibration: int = 3, frames: int = 30, fps: float = 30.0, seed: int = 0,
                    conditions: list[str] | None = None, noise_scale: float = 1.0) -> list[Trial]:
    """All trials of an experiment: per subject, condition and iteration, every target once,
    plus ``n_calibration`` trials per calibration target (per subject and condition)."""
    rng = np.random.default_rng(seed)
    if subjects is None:
        subjects = [Subject(f"S{i + 1}", float(rng.uniform(0.95, 1.05)), float(rng.normal(0, 3)),
                            float(rng.normal(0, 3))) for i in range(4 if layout.name == "e1" else 1)]
    conds = conditions or list(layout.cameras)
    trials: list[Trial] = []
    up = np.array([0.0, 0.0, 1.0])
    for subj in subjects:
        for cond in conds:
            cam = layout.cameras[cond]
            plan = [(t, True, k) for t in layout.calibration_targets for k in range(n_calibration)]
            plan += [(t, False, k) for k in range(n_iterations) for t in layout.targets]
            for tid, is_cal, k in plan:
                target = layout.scene.target(tid).center
                probe = build_person(0, np.zeros(2), 0.0, {}, scale=subj.scale)
                eye = probe.keypoints["right_eye"]
                u = (target - eye) / np.linalg.norm(target - eye)
                side = np.cross(u, up)
                side /= max(np.linalg.norm(side), 1e-9)
                az = math.radians(subj.bias_az_deg + rng.normal(0, subj.motor_sigma_deg))
                el = math.radians(subj.bias_el_deg + rng.normal(0, subj.motor_sigma_deg))
                aim = rotate(rotate(u, up, az), side, el)
                final, info = _pose(subj, aim)
                lowered, _ = _pose(subj, rotate(aim, side, -math.radians(55)))
                seq, times = [], []
                n_rise = max(frames // 5, 1)
                for f in range(frames):
                    if f < n_rise:
                        a = (f + 1) / (n_rise + 1)
                    elif f >= frames - n_rise:
                        a = (frames - f) / (n_rise + 1)
                    else:
                        a = 1.0
                    tremor = rng.normal(0, 0.004, 3)
                    pose = {n: lowered[n] * (1 - a) + final[n] * a + (tremor if "wrist" in n or "index" in n else 0)
                            for n in final}
                    seq.append(observe_joints(pose, cam, rng, noise_scale=noise_scale))
                    times.append(f / fps)
                trials.append(Trial(subj.name, cond, tid, is_cal, k, cam, np.array(times), seq, final,
                                    {"subject": subj, "aim": aim, **info}))
    return trials
