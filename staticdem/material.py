"""Isotropic elastic material and the paper's stiffness constants."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import SceneError


@dataclass(frozen=True)
class Material:
    """Young's modulus E (Pa), Poisson's ratio nu and density (kg/m^3).

    nu must lie in [0, 0.5): with nu < 0 the volumetric stiffness Kv of eq. 17 is
    negative, and the volumetric potentials would no longer be positive.
    """

    E: float
    nu: float
    density: float = 1.0

    def __post_init__(self) -> None:
        for key, value in (("E", self.E), ("nu", self.nu), ("density", self.density)):
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not np.isfinite(value)
            ):
                raise SceneError(f"material.{key}: expected a finite number, got {value!r}")
        if self.E <= 0:
            raise SceneError(f"material.E: must be > 0, got {self.E!r}")
        if not -1.0 < self.nu < 0.5:
            raise SceneError(
                f"material.nu: must be in [0, 0.5), got {self.nu!r} "
                "(Kv = E nu / ((1 + nu)(1 - 2 nu)) must be finite and >= 0)"
            )
        if self.density <= 0:
            raise SceneError(f"material.density: must be > 0, got {self.density!r}")

    @property
    def Ks(self) -> float:
        """Ks = E / (1 + nu) = 2 mu (eq. 16)."""
        return self.E / (1.0 + self.nu)

    @property
    def Kv(self) -> float:
        """Kv = E nu / ((1 + nu)(1 - 2 nu)) = lambda (eq. 17)."""
        return self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))
