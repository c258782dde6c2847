import json

import pytest

from deixis.errors import InputError
from deixis.io.azure_kinect import load_azure_kinect_calibration


@pytest.mark.parametrize(("cameras", "message"), [
    ([], "no camera with Purpose CALIBRATION_CameraPurposeDepth"),
    (["depth"], "Cameras entries must be objects, got str"),
    ([[1, 2]], "Cameras entries must be objects, got list"),
    ([{"Purpose": "CALIBRATION_CameraPurposePhotoVideo"}],
     "no camera with Purpose CALIBRATION_CameraPurposeDepth"),
])
def test_malformed_camera_list_is_an_input_error(tmp_path, cameras, message):
    path = tmp_path / "calibration.json"
    path.write_text(json.dumps({"CalibrationInformation": {"Cameras": cameras}}))
    with pytest.raises(InputError, match=message):
        load_azure_kinect_calibration(path)


def test_missing_camera_list_is_an_input_error(tmp_path):
    path = tmp_path / "calibration.json"
    path.write_text(json.dumps({"CalibrationInformation": {}}))
    with pytest.raises(InputError, match="missing CalibrationInformation.Cameras"):
        load_azure_kinect_calibration(path)
