"""MuJoCo models (MJCF) in tumble: the planar importer (``import_mjcf``) and the models a task's
``figure = "mjcf:..."`` names (``resolve``). docs/mujoco.md says what is mapped and how.

Everything here needs the optional extra ``tumble[mujoco]`` (the ``mujoco`` package), imported
when first used.
"""

from __future__ import annotations

from tumble.mjcf.importer import PlanarityError, import_mjcf, resolve

__all__ = ["PlanarityError", "import_mjcf", "resolve"]
