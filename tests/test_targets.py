import numpy as np
import pytest

from deixis.errors import InputError
from deixis.io.scenes import load_scene
from deixis.targets import intersect_plane, resolve_ray, scene_from_dict

SCENE = """planes:
  - {name: ceiling, point: [0, 0, 2.7], normal: [0, 0, -1]}
  - {name: wall, point: [4.0, 0, 0], normal: [-1, 0, 0]}
targets:
  - {id: C1, plane: ceiling, center: [2.0, -1.4, 2.7], size: [0.7, 0.7]}
  - {id: W1, plane: wall, center: [4.0, 0.0, 1.5], size: [0.7, 0.7]}
  - {id: cup, center: [1.5, 0.3, 0.0]}     # a point target with no plane
"""


@pytest.fixture
def scene(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(SCENE)
    return load_scene(p)


def test_loads_the_documented_scene(scene):
    assert [p.name for p in scene.planes] == ["ceiling", "wall"]
    assert scene.target("C1").size == (0.7, 0.7) and scene.target("cup").plane is None


@pytest.mark.parametrize(
    ("d", "reason"),
    [((0.0, 1.0, 0.0), "parallel"), ((-1.0, 0.0, 0.0), "behind")],
)
def test_explicit_misses(scene, d, reason):
    h = intersect_plane(np.array([0, 0, 1.5]), np.array(d), scene.plane("wall"))
    assert h.point is None and reason in h.reason


def test_grazing_and_first_plane_wins(scene):
    o = np.array([0.0, 0, 1.5])
    # nearly parallel to the wall but rising: the ceiling is met first
    r = resolve_ray(scene, o, np.array([1.0, 0.0, 0.5]))
    assert r.plane == "ceiling" and r.hit[2] == pytest.approx(2.7)
    g = intersect_plane(o, np.array([1.0, 1e-7, 0.0]) / np.linalg.norm([1.0, 1e-7, 0.0]), scene.plane("wall"))
    assert g.point is not None and g.point[0] == pytest.approx(4.0)


def test_exactly_on_an_edge(scene):
    o = np.array([0.0, 0.0, 1.5])
    edge = np.array([4.0, 0.35, 1.5])  # the right edge of W1
    r = resolve_ray(scene, o, edge - o, sigma_rad=0.02)
    assert r.target == "W1" and r.hit == pytest.approx(edge)
    assert r.probabilities["W1"] > 0.5


def test_eq15_nearest_centre_and_probabilities(scene):
    o = np.array([0.0, 0.0, 1.5])
    r = resolve_ray(scene, o, np.array([4.0, 0.1, 0.0]), sigma_rad=0.05)
    assert r.target == "W1" and r.distance_m == pytest.approx(np.hypot(0.1, 0), abs=1e-9)
    assert abs(sum(r.probabilities.values()) - 1) < 1e-9 and r.most_probable == "W1"
    # pointing far from every target: "none" is the most probable
    far = resolve_ray(scene, o, np.array([4.0, -3.0, -1.0]), sigma_rad=0.02)
    assert far.most_probable == "none"


def test_restricting_to_the_task_plane(scene):
    o = np.array([0.0, 0, 1.5])
    r = resolve_ray(scene, o, np.array([1.0, 0.0, 0.5]), planes=["wall"])
    assert r.plane == "wall" and r.target == "W1"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("planes:\n  - {name: w, point: [0, 0, 0], normal: [0, 0, 0]}\n", r"line 2 \(planes\[0\]\): normal must not be zero"),
        ("planes:\n  - {name: w, point: [4, 0, 0], normal: [-1, 0, 0]}\ntargets:\n  - {id: A, plane: w, center: [3, 0, 1]}\n",
         r"line 4 \(targets\[0\]\): center .* is 1.000 m off its plane"),
        ("targets:\n  - {id: A, center: [0, 0, 1]}\n  - {id: A, center: [1, 0, 1]}\n", "line 3.*duplicate target id 'A'"),
        ("targets:\n  - {id: A, plane: nowhere, center: [0, 0, 1]}\n", "plane 'nowhere' is not defined"),
        ("targets:\n  - {id: A, center: [0, 0]}\n", "center must be 3 numbers"),
        ("planes: [\n", "not valid YAML"),
        ("colour: red\n", r"unknown key\(s\) \['colour'\]"),
        ("", "a scene must be a mapping"),
    ],
)
def test_bad_scene_files_point_at_the_line(tmp_path, text, match):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(InputError, match=match):
        load_scene(p)


def test_scene_needs_content():
    with pytest.raises(InputError, match="no planes and no targets"):
        scene_from_dict({"planes": [], "targets": []})


def test_point_target_by_its_distance_from_the_ray(scene):
    o = np.array([0.0, 0.0, 1.5])
    cup = scene.target("cup").center
    r = resolve_ray(scene, o, cup - o, sigma_rad=0.05)
    assert r.target == "cup" and r.distance_m == pytest.approx(0.0, abs=1e-9)
    away = resolve_ray(scene, o, np.array([1.0, 0.0, 0.0]), sigma_rad=0.05)
    assert away.target == "W1"
