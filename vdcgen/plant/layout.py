"""The plant state y as named parts, defined once for both machines and the loop analysis.

    y = [θ (n), θ̇ (n), z of every cylinder (4 each: s, ṡ, pa, pb), e of every lagged ideal actuator (1 each)]

in joint order within each part. A machine may mix cylinders and ideal actuators; an ideal
actuator without a lag (time_constant 0) has no state.
"""
from __future__ import annotations

from dataclasses import dataclass

CYLINDER_STATE = ("spool", "spool_rate", "pa", "pb")


@dataclass(frozen=True)
class PlantLayout:
    n: int
    cylinders: tuple[int, ...]       # joint index of every cylinder, in joint order
    lagged: tuple[int, ...]          # joint index of every lagged ideal actuator, in joint order

    @property
    def size(self) -> int:
        return 2 * self.n + 4 * len(self.cylinders) + len(self.lagged)

    @property
    def z_start(self) -> int:
        return 2 * self.n

    @property
    def e_start(self) -> int:
        return 2 * self.n + 4 * len(self.cylinders)

    def cylinder(self, y, k: int) -> tuple:
        """(s, ṡ, pa, pb) of cylinder k (its place among the cylinders)."""
        i = self.z_start + 4 * k
        return tuple(y[i + j] for j in range(4))

    def pressure_index(self, k: int, side: int) -> int:
        """Index of pa (side 0) or pb (side 1) of cylinder k in y."""
        return self.z_start + 4 * k + 2 + side

    def effort(self, y, k: int):
        """e of lagged ideal actuator k (its place among the lagged ones)."""
        return y[self.e_start + k]

    def names(self, joints, cylinder_names, lagged_names) -> list[str]:
        """A name for every entry of y."""
        out = [f"q[{j}]" for j in joints] + [f"dq[{j}]" for j in joints]
        out += [f"{v}[{c}]" for c in cylinder_names for v in CYLINDER_STATE]
        return out + [f"effort[{a}]" for a in lagged_names]
