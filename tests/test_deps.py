import pytest

from deixis._deps import require
from deixis.errors import MissingDependencyError


def test_an_installed_package_that_does_not_load_is_not_called_missing(tmp_path, monkeypatch):
    # a package whose import fails inside (as pyrealsense2 without libusb-1.0.so.0): its own error,
    # not "not installed; pip install" (the package is installed)
    pkg = tmp_path / "deixis_broken_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("raise ImportError('libusb-1.0.so.0: cannot open shared object file')\n")
    (tmp_path / "deixis_half_pkg.py").write_text("import deixis_no_such_dependency_xyz\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(MissingDependencyError, match=r"deixis_broken_pkg is installed but could not be loaded: "
                                                     r"libusb-1.0.so.0: .*apt-get install libusb-1.0-0"):
        require("deixis_broken_pkg", "realsense")
    with pytest.raises(MissingDependencyError, match=r"is installed but could not be loaded: "
                                                     r"No module named 'deixis_no_such_dependency_xyz'"):
        require("deixis_half_pkg", "realsense")
    with pytest.raises(MissingDependencyError, match=r"not installed; install with: pip install 'deixis\[realsense\]'"):
        require("deixis_no_such_module_xyz", "realsense")
    with pytest.raises(MissingDependencyError, match=r"torch is needed .* not installed"):
        require("deixis_no_such_module_xyz.sub", "train", package="torch")
