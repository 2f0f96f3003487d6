"""Optional extras: one way to import a package that an extra provides.

The DES core needs only the standard library. Physics and MPC (``sim``), plotting
(``report``) and distributed execution (``dist``) are optional extras declared in
``pyproject.toml``. Importing a package of a missing extra raises
:class:`~swarmdes.foundation.errors.MissingExtraError` naming the extra, never a bare
``ModuleNotFoundError`` from deep inside a dependency.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import MissingExtraError

__all__ = ["missing_extra", "require", "optional_import", "EXTRA_OF"]

#: The extra that provides each optional top-level package (one home for this fact).
EXTRA_OF: dict[str, str] = {
    "numpy": "sim",
    "scipy": "sim",
    "pybullet": "sim",
    "casadi": "sim",
    "daqp": "sim",
    "matplotlib": "report",
    "dask": "dist",
    "distributed": "dist",
}


def missing_extra(module: str, extra: str | None = None) -> MissingExtraError:
    """The error to raise when ``module`` (part of ``swarmdes[extra]``) cannot be
    imported; ``extra`` defaults to the one :data:`EXTRA_OF` names for the package."""
    if extra is None:
        extra = EXTRA_OF.get(module.split(".")[0], "sim")
    return MissingExtraError(
        f"{module} is not installed; this feature needs the '{extra}' extra: "
        f"install swarmdes[{extra}] (pip install 'swarmdes[{extra}]')",
        name=module,
    )


def require(module: str, extra: str | None = None) -> ModuleType:
    """Import and return ``module``, or raise :class:`MissingExtraError` naming ``extra``.

    Used for heavy dependencies that are imported only when an object needing them is
    built, so that importing the package that uses them stays cheap.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise missing_extra(module, extra) from exc


def optional_import(module: str) -> ModuleType | None:
    """``module`` if it can be imported, else ``None`` (for optional fast paths)."""
    try:
        return importlib.import_module(module)
    except ImportError:
        return None
