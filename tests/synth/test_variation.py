"""The wide randomisation: factors recorded, ranges held, families distinct, sensors."""

import numpy as np
import pytest

from deixis.errors import InputError
from deixis.noise import get_noise_model
from deixis.synth import render_pointing_scene, sample_scene
from deixis.synth.body import finger_forearm_deg
from deixis.synth.sensor import SENSORS, SensorArtefacts, apply_depth_noise, sensor_artefacts
from deixis.synth.variation import (
    FAMILIES,
    HELD_OUT_FAMILIES,
    TUNING_FAMILIES,
    Variation,
    get_family,
    sample_wide_arm,
    toward_camera,
)


def test_families_split_tuning_from_held_out():
    assert set(TUNING_FAMILIES) | set(HELD_OUT_FAMILIES) == set(FAMILIES) and len(FAMILIES) == 6
    assert not set(TUNING_FAMILIES) & set(HELD_OUT_FAMILIES)
    assert {v.sensor for v in FAMILIES.values()} == set(SENSORS)
    with pytest.raises(InputError, match="unknown family 'x'"):
        get_family("x")


def test_wide_arm_ranges():
    rng = np.random.default_rng(0)
    var = Variation()
    arms = [sample_wide_arm(rng, np.array([1.0, 0, 0]), None, var, "right") for _ in range(200)]
    ff = np.array([finger_forearm_deg(a) for a in arms])
    assert ff.max() <= 50.0 + 1e-6 and ff.min() < 5 and np.percentile(ff, 90) > 35
    assert all(0.8 <= a.hand_scale <= 1.2 and 0.8 <= a.finger_radius_scale <= 1.3 for a in arms)
    assert {a.thumb for a in arms} == {"tucked", "out", "up"}
    assert {a.sleeve for a in arms} == {"none", "sleeve", "cuff"}
    assert max(abs(a.wrist_flex_deg) for a in arms) <= 40.0


def test_toward_camera_angle():
    rng = np.random.default_rng(1)
    hand, cam = np.array([2.0, 0.3, 1.2]), np.array([0.0, 0.0, 0.74])
    los = (cam - hand) / np.linalg.norm(cam - hand)
    for _ in range(20):
        d = toward_camera(rng, hand, cam, (10.0, 30.0))
        assert 10.0 - 1e-6 <= np.degrees(np.arccos(d @ los)) <= 30.0 + 1e-6


def test_family_scene_records_every_factor():
    s = render_pointing_scene(seed=[3, 1], variation="realsense_d435-b")
    h = s.truth.hand
    f = h.factors
    assert f["family"] == "realsense_d435-b" and f["sensor"] == "realsense_d435"
    for key in ("finger_forearm_deg", "wrist_flex_deg", "roll_deg", "thumb", "hand_scale",
                "finger_radius_scale", "sleeve", "occluder", "angle_to_los_deg", "form"):
        assert key in f, key
    assert f["thumb"] in ("tucked", "up") and f["sleeve"] in ("sleeve", "none")
    center = (h.mcp + h.fingertip) / 2
    # the recorded angle is the axis angle between the finger and the line of sight to the hand
    assert 0.0 <= h.angle_to_los_deg <= 90.0
    assert abs(np.degrees(np.arccos(abs(h.direction @ center) / np.linalg.norm(center))) - h.angle_to_los_deg) < 15
    # the seed's generator is unchanged by default
    assert render_pointing_scene(seed=3).truth.hand.factors["family"] == "seed"
    assert sample_scene(np.random.default_rng(0)).family == "seed"


def test_sensor_presets_artefacts():
    h, w = 120, 160
    z = np.full((h, w), 3.0, np.float32)
    z[40:80, 60:100] = 1.0  # a box in front of a wall
    cos_view = np.ones((h, w), np.float32)
    d435 = apply_depth_noise(z, cos_view, np.random.default_rng(0), sensor_artefacts("realsense_d435"),
                             focal_px=100.0)
    # the stereo shadow: background left of the box the second imager cannot see
    # (f b (1/z_bg - 1/z_fg) = 100 * 0.05 * (1/3 - 1) = 3.3 px)
    assert (d435[45:75, 57:60] == 0).mean() > 0.9 and (d435[45:75, 20:40] == 0).mean() < 0.1
    # edge fattening: the box's depth leaks to the right of it
    assert (np.abs(d435[45:75, 100:102] - 1.0) < 0.1).mean() > 0.4
    tof = apply_depth_noise(z, cos_view, np.random.default_rng(0), sensor_artefacts("azure_kinect"))
    assert np.median(np.abs(tof[50:70, 70:90] - 1.0)) < 0.004
    # the Kinect preset is the old default
    assert SENSORS["kinect_v1"] == SensorArtefacts()
    with pytest.raises(InputError, match="unknown sensor"):
        sensor_artefacts("kinect_v3")


def test_multipath_reads_farther_in_front_of_a_surface():
    h, w = 60, 60
    z = np.full((h, w), 1.10, np.float32)
    z[20:40, 20:40] = 1.0  # 10 cm in front of a wall: inside the multipath range
    art = SensorArtefacts(noise="constant", lateral_jitter_px=0, quantise=False, noise_scale=1e-6,
                          flying_pixel_fraction=0, multipath=0.3)
    out = apply_depth_noise(z, np.ones((h, w), np.float32), np.random.default_rng(0), art)
    assert 0.001 < float(np.median(out[25:35, 25:35] - 1.0)) < 0.03


def test_stereo_loses_depth_on_thin_structures():
    h, w = 60, 80
    z = np.full((h, w), 2.5, np.float32)  # the wall
    z[20:40, 10:30] = 2.0  # a palm, 20 px wide
    z[28:31, 30:60] = 2.0  # a finger, 3 px wide, 30 px long
    art = SensorArtefacts(noise="constant", lateral_jitter_px=0, quantise=False, noise_scale=1e-6,
                          flying_pixel_fraction=0, thin_structure_px=5)
    out = apply_depth_noise(z, np.ones((h, w), np.float32), np.random.default_rng(0), art)
    assert np.allclose(out[22:38, 12:28], 2.0, atol=1e-3)  # the palm keeps its depth
    assert np.allclose(out[28:31, 36:60], 2.5, atol=1e-3)  # the distal finger reads the wall
    assert np.allclose(out[28:31, 30:32], 2.0, atol=0.5) and float(out[29, 30]) < 2.5
    assert SENSORS["realsense_d435"].thin_structure_px > 0 and SENSORS["kinect_v1"].thin_structure_px == 0


def test_quantisation_lives_in_the_noise_model():
    k, rs, az = (get_noise_model(n) for n in ("kinect", "realsense_d4xx", "azure_kinect"))
    assert float(k.quantisation_step_m(2.0)) == pytest.approx(2.85e-3 * 4)
    assert float(rs.quantisation_step_m(2.0)) == pytest.approx(4 / (32 * 424 * 0.05))
    assert float(az.quantisation_step_m(2.0)) == 0.0
    e = float(k.effective_sigma(2.0))
    assert e == pytest.approx(np.hypot(float(k.sigma(np.array([2.0]))[0]), 2.85e-3 * 4 / np.sqrt(12)))
    assert float(az.sigma(np.array([1.0]))[0]) == pytest.approx(0.00145)
    assert float(az.sigma(np.array([1.0]), np.radians(80))[0]) > 2 * 0.00145
