"""The versions of the packages this project's numbers depend on.

MuJoCo changes results bitwise between releases (4.1.0 gives other success curves than 4.0.1),
so a cached skill or a finished run is reused only under the versions it was made with.
"""

from __future__ import annotations

import platform
from importlib import metadata

PACKAGES = ("mujoco", "torch", "numpy", "eclipse-zenoh")
"""What a report states."""

RESULT_PACKAGES = ("mujoco", "torch", "numpy")
"""The packages whose version changes a run's numbers (the simulator, the embedding's training,
the optimiser's linear algebra): part of what decides whether a finished run is reused."""

SKILL_PACKAGES = ("mujoco", "numpy")
"""The packages whose version changes a learned skill (no torch in it)."""


def package_versions(packages: tuple[str, ...] = PACKAGES) -> dict[str, str]:
    """The installed version of each of ``packages`` (``not installed`` if absent)."""
    out = {}
    for name in packages:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def versions() -> dict[str, str]:
    """Python and the packages a report states."""
    return {"python": platform.python_version(), **package_versions()}
