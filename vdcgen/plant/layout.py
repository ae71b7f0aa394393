"""The plant state y as named parts, defined once for both machines and the loop analysis.

    y = [θ (n), θ̇ (n), the state of every actuator, in joint order]

Each actuator's part is its kind's state entries (vdcgen.plant.actuators: `state(p)`): a
hydraulic cylinder's and a hydraulic motor's [s, ṡ, pa, pb] (spool, spool_velocity, pa, pb), a
lagged ideal actuator's [e] (effort), an ideal actuator without a lag none. So the rig (two
cylinders) is [θ1, θ2, θ̇1, θ̇2, s1, ṡ1, pa1, pb1, s2, ṡ2, pa2, pb2], and a machine of unlagged
ideal actuators [θ, θ̇].
"""
from __future__ import annotations

from dataclasses import dataclass

from .actuators import kind


@dataclass(frozen=True)
class Part:
    """One actuator's entries of y."""
    joint: int                                  # its joint's index
    actuator: str                               # its name
    start: int                                  # its first entry in y
    names: tuple[str, ...]                      # its entries
    pressures: tuple[int, int] | None           # the indices of pa, pb in y (None: no chambers)

    @property
    def stop(self) -> int:
        return self.start + len(self.names)

    def of(self, y) -> tuple:
        """Its entries of y, one by one (numpy or CasADi)."""
        return tuple(y[i] for i in range(self.start, self.stop))

    def index(self, name: str) -> int:
        """The index in y of its entry `name`."""
        return self.start + self.names.index(name)


@dataclass(frozen=True)
class PlantLayout:
    n: int
    parts: tuple[Part, ...]          # one per actuator, in joint order

    @classmethod
    def of(cls, n: int, actuators) -> "PlantLayout":
        """The layout of `actuators` (plant parameters, one per joint, in joint order)."""
        parts, start = [], 2 * n
        for j, p in enumerate(actuators):
            names, at = tuple(kind(p).state(p)), kind(p).PRESSURES
            parts.append(Part(j, p.name, start, names, None if at is None else (start + at[0], start + at[1])))
            start += len(names)
        return cls(n, tuple(parts))

    @property
    def size(self) -> int:
        return self.parts[-1].stop if self.parts else 2 * self.n

    @property
    def hydraulic(self) -> tuple[Part, ...]:
        """The parts with chambers (cylinders and motors), in joint order: the step's pa, pb."""
        return tuple(p for p in self.parts if p.pressures is not None)

    def pressure_indices(self, side: int) -> list[int]:
        """The index in y of pa (side 0) or pb (side 1) of every hydraulic part, in joint order."""
        return [p.pressures[side] for p in self.hydraulic]

    def names(self, joints) -> list[str]:
        """A name for every entry of y."""
        out = [f"q[{j}]" for j in joints] + [f"dq[{j}]" for j in joints]
        return out + [f"{v}[{p.actuator}]" for p in self.parts for v in p.names]
