"""requirements.lock: every input pin locked at its version, every entry pinned with hashes, the set-up installs it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements.lock"
HASH = re.compile(r"--hash=sha256:([0-9a-f]{64})")


def logical_lines(text: str) -> list[str]:
    """pip's requirement-file lines: comments dropped, backslash continuations joined, blanks skipped."""
    lines, current = [], ""
    for raw in text.splitlines():
        line = re.sub(r"(^|\s)#.*$", "", raw).rstrip()
        if line.endswith("\\"):
            current += line[:-1] + " "
            continue
        current += line
        if current.strip():
            lines.append(current.strip())
        current = ""
    if current.strip():
        lines.append(current.strip())
    return lines


def parse_lock(text: str) -> dict[str, tuple[Requirement, list[str]]]:
    """canonical name -> (requirement, sha256 hashes); raises ValueError on anything that is not `name==version`
    followed by at least one `--hash=sha256:` (no options, paths, URLs or editables)."""
    entries: dict[str, tuple[Requirement, list[str]]] = {}
    for line in logical_lines(text):
        spec, *options = line.split()
        hashes = [m.group(1) for m in map(HASH.fullmatch, options) if m]
        if spec.startswith("-") or len(hashes) != len(options) or not hashes:
            raise ValueError(f"not a hashed pin: {line[:80]}")
        req = Requirement(spec)
        (clause,) = req.specifier  # exactly one clause
        if clause.operator != "==" or "*" in clause.version or req.url:
            raise ValueError(f"not an exact pin: {spec}")
        name = canonicalize_name(req.name)
        if name in entries:
            raise ValueError(f"locked twice: {name}")
        entries[name] = (req, hashes)
    return entries


def input_pins(path: Path, seen: list[Path]) -> list[Requirement]:
    """The requirements of `path` and of every file it includes with `-r` (paths relative to the including file)."""
    seen.append(path)
    reqs = []
    for line in logical_lines(path.read_text()):
        if line.startswith(("-r ", "--requirement ")):
            reqs += input_pins(path.parent / line.split(maxsplit=1)[1], seen)
        elif line.startswith("-"):
            raise AssertionError(f"{path.name}: option not expected in an input: {line}")
        else:
            reqs.append(Requirement(line))
    return reqs


def locked_version(req: Requirement) -> Version:
    (clause,) = req.specifier
    return Version(clause.version)


def stamp_rule(makefile: str) -> tuple[str, list[str]]:
    """The `$(STAMP):` rule of the Makefile: (prerequisites, recipe lines)."""
    lines = makefile.replace("\\\n", " ").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("$(STAMP):"))
    recipe = []
    for line in lines[start + 1:]:
        if not line.startswith("\t"):
            break
        recipe.append(line.strip())
    return lines[start].split(":", 1)[1], recipe


@pytest.fixture(scope="module")
def lock():
    return parse_lock(LOCK.read_text())


@pytest.fixture(scope="module")
def makefile():
    return (ROOT / "Makefile").read_text()


def test_every_input_pin_is_locked_at_its_version(lock):
    files: list[Path] = []
    pins = input_pins(ROOT / "requirements-dev.txt", files)
    assert sorted(p.name for p in set(files)) == sorted(p.name for p in ROOT.glob("requirements*.txt"))
    assert len(pins) >= 20
    for pin in pins:
        (clause,) = pin.specifier
        assert clause.operator == "==", f"input not pinned: {pin}"
        name = canonicalize_name(pin.name)
        assert name in lock, f"{pin} missing from requirements.lock (run `make lock`)"
        locked = locked_version(lock[name][0])
        # a local label (torch's +cpu wheel) is the same release: `==2.13.0` admits 2.13.0+cpu, nothing else
        assert pin.specifier.contains(locked) and locked.public == Version(clause.version).public, \
            f"{pin} locked at {locked} (run `make lock`)"


def test_lock_entries_are_exact_pins_with_hashes(lock):
    assert len(lock) > 100  # transitive packages too, not only the ~25 inputs
    for name, (req, hashes) in lock.items():
        assert not req.extras and req.marker is None, name
        assert all(len(h) == 64 for h in hashes), name
    # the set-up's own tools: the installer and the build backend of `pip install --no-build-isolation -e .`
    assert {"pip", "setuptools", "pybind11", "cmeel-eigen", "pin", "packaging"} <= lock.keys()
    assert all(not line.lstrip().startswith(("-i", "--index-url", "--extra-index-url", "-f", "--find-links"))
               for line in LOCK.read_text().splitlines())


def test_parser_rejects_what_pip_would_not_check():
    good = "a==1.0 \\\n    --hash=sha256:" + "0" * 64 + "\n    # via b\n"
    assert list(parse_lock(good)) == ["a"]
    for bad in ("a==1.0\n", "a>=1.0 --hash=sha256:" + "0" * 64, "a==1.* --hash=sha256:" + "0" * 64,
                "-e . --hash=sha256:" + "0" * 64, "a==1.0 --hash=md5:0123", good + good.replace("a==1.0", "A==2")):
        with pytest.raises(ValueError):
            parse_lock(bad)


def test_makefile_installs_only_the_lock(makefile, lock):
    prerequisites, recipe = stamp_rule(makefile)
    assert "requirements.lock" in prerequisites.split()
    installs = [line for line in recipe if "pip install" in line]
    assert len(installs) == 3, installs
    *locked, editable = installs
    # the lock's own pip first (so the venv's bundled pip 23.2 installs nothing else), then the whole lock with it
    assert "--require-hashes --no-deps -r $(VENV)/pip.lock" in locked[0]
    assert any("sed -n '/^pip==/" in line and "requirements.lock > $(VENV)/pip.lock" in line for line in recipe)
    assert "--require-hashes -r requirements.lock" in locked[1]
    assert not any("--upgrade" in line or " -U " in line for line in installs)
    assert all(flag in editable for flag in ("--no-deps", "--no-build-isolation", "-e ."))
    # what that sed range cuts from the lock: pip's entry alone, with its hashes
    lines = LOCK.read_text().splitlines(keepends=True)
    start = next(i for i, line in enumerate(lines) if line.startswith("pip=="))
    end = next(i for i in range(start, len(lines)) if re.match(r" *# via", lines[i]))
    assert parse_lock("".join(lines[start:end + 1])).keys() == {"pip"}
    # the installer's pin that `make lock` adds is the one locked
    (pip_pin,) = re.findall(r"^LOCK_PIP\s*:=\s*(\S+)", makefile, re.M)
    assert locked_version(lock["pip"][0]) == locked_version(Requirement(pip_pin))
