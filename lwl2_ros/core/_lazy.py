"""Lazy re-exports for the package `__init__`s of lwl2_ros.core (PEP 562).

A package lists its public names in `__all__`, imports them under `TYPE_CHECKING` for type checkers, and gets
`__getattr__` and `__dir__` from `lazy_exports`: each name is imported from its module on first use. Importing a
package therefore imports none of its modules, so importing one module (the judge's `robot_spec`) stays cheap and
no package `__init__` takes part in an import cycle."""

from __future__ import annotations

import importlib
import sys

TYPE_CHECKING = False  # (True for type checkers; importing a package imports neither typing nor collections.abc)
if TYPE_CHECKING:
    from collections.abc import Callable, Mapping


def lazy_exports(package: str, modules: Mapping[str, tuple[str, ...]]
                 ) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """`__getattr__` and `__dir__` for `package`: `modules` maps a module (relative to `package`, e.g. ".ik") to
    the names it exports; a name is imported on first access and kept on the package."""
    where = {name: module for module, names in modules.items() for name in names}

    def __getattr__(name: str) -> object:
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module, package), name)
        setattr(sys.modules[package], name, value)  # later look-ups find it without `__getattr__`
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(where))

    return __getattr__, __dir__
