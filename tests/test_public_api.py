"""The public surface is explicit: ``__all__`` lists it and every name resolves."""

import deixis

EXPECTED = {
    "DIRECTION_METHODS", "Box", "Camera", "DeixisError", "DirectionEstimate", "HandDirection",
    "InputError", "InputTypeError", "Intrinsics", "MissingDependencyError", "OutputExistsError",
    "RGBDFrame", "Segment", "SourceError", "__version__", "camera_from_camera_info",
    "camera_from_dict", "davis_kahan_bound", "estimate_direction", "estimate_hand_direction",
    "get_noise_model", "load_camera", "points_from_depth", "project_points", "save_camera",
    "segment_box",
}


def test_public_surface_is_pinned():
    assert set(deixis.__all__) == EXPECTED
    for name in deixis.__all__:
        assert hasattr(deixis, name), name


def test_errors_are_value_and_type_errors():
    assert issubclass(deixis.InputError, ValueError)
    assert issubclass(deixis.InputTypeError, TypeError)
    assert issubclass(deixis.MissingDependencyError, ImportError)


def test_missing_extra_message():
    import pytest

    from deixis._deps import require

    with pytest.raises(deixis.MissingDependencyError,
                       match=r"install with: pip install 'deixis\[realsense\]'"):
        require("no_such_module_xyz", "realsense", package="pyrealsense2")


def test_py_typed_shipped():
    from importlib.resources import files

    assert files("deixis").joinpath("py.typed").is_file()
