"""Where the package's data folders are found: the source tree, the install prefix, AMENT_PREFIX_PATH."""

from __future__ import annotations

import sys
from pathlib import Path

from lwl2_ros.core.share_dirs import install_prefix, share_dirs


def test_an_installed_package_finds_its_prefix_share_first_after_the_tree(tmp_path, monkeypatch):
    pkg = tmp_path / "install" / "lwl2_ros" / "lib" / "python3.11" / "site-packages" / "lwl2_ros"
    pkg.mkdir(parents=True)
    monkeypatch.setenv("AMENT_PREFIX_PATH", f"{tmp_path / 'other'}:{tmp_path / 'install' / 'lwl2_ros'}")
    prefix = tmp_path / "install" / "lwl2_ros"
    assert install_prefix(pkg) == prefix
    dirs = share_dirs("models", pkg)
    assert dirs[:3] == [pkg.parent / "models", prefix / "share" / "lwl2_ros" / "models",
                        tmp_path / "other" / "share" / "lwl2_ros" / "models"]
    assert dirs[-1] == Path(sys.prefix) / "share" / "lwl2_ros" / "models"
    assert len(dirs) == len(set(dirs))  # the prefix named twice is listed once


def test_a_checkout_has_no_install_prefix_and_finds_its_own_models(monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    root = Path(__file__).resolve().parents[2]
    assert install_prefix(root / "lwl2_ros") is None
    assert share_dirs("models")[0] == root / "models" and (root / "models" / "theo" / "robot.yaml").is_file()
