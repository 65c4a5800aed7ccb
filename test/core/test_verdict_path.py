"""Which verdict path runs: the native extension is required unless LWL2_NATIVE=0 selects the Python path
explicitly; a missing extension is an error naming the fix, never a silent switch."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from lwl2_ros.core import native

REPO = Path(__file__).resolve().parents[2]

# Fault injected on purpose: an import hook that hides the built extension, as in a checkout where it was never built.
HIDE_NATIVE = '''
import importlib.abc, sys
class Hide(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "lwl2_ros.core._native":
            raise ImportError("hidden by the test")
        return None
sys.meta_path.insert(0, Hide())
'''

PROBE = HIDE_NATIVE + '''
import json
from lwl2_ros.core import native
from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.robot.kinematics import RobotKinematics
out = {"built": native.built()}
try:
    checker = FeasibilityChecker(RobotKinematics("theo"))
    out.update(path=native.verdict_path(), native=checker.native is not None)
except Lwl2Error as err:
    out.update(error=f"{type(err).__name__}: {err}")
print(json.dumps(out))
'''


def _probe(**env: str) -> dict:
    full = {k: v for k, v in os.environ.items() if k != "LWL2_NATIVE"} | env | {"PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, "-c", PROBE], cwd=REPO, env=full, capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_the_native_extension_is_built_unless_the_python_path_is_selected():
    """CI builds the extension: this fails where it is missing and LWL2_NATIVE is not 0."""
    if native.python_selected():  # LWL2_NATIVE=0: the Python verdicts, and said so
        assert native.verdict_path() == "python"
        return
    assert native.built(), native._IMPORT_ERROR + "; " + native.BUILD_HINT
    assert native.verdict_path() == "native"


def test_a_missing_extension_is_an_error_naming_the_fix_and_lwl2_native_0_selects_python():
    missing = _probe()
    assert missing["built"] is False
    assert "NativeError" in missing["error"] and "pip install --no-build-isolation -e ." in missing["error"]
    assert "LWL2_NATIVE=0" in missing["error"]
    chosen = _probe(LWL2_NATIVE="0")
    assert chosen == {"built": False, "path": "python", "native": False}


def test_verdict_path_follows_the_switch(monkeypatch):
    monkeypatch.setenv("LWL2_NATIVE", "0")
    assert native.verdict_path() == "python" and "LWL2_NATIVE=0" in native.verdict_path_note()
    monkeypatch.delenv("LWL2_NATIVE")
    if native.built():
        assert native.verdict_path() == "native" and native.use_native()
