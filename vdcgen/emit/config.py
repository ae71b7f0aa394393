"""One emit configuration: how whole-machine functions are composed, and how the harness builds them."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..scalar import SCALARS, Scalar

INLINE_POLICIES = ("auto", "always", "never")


@dataclass(frozen=True)
class EmitConfig:
    """`inline`: expand whole-machine functions into straight-line code ("auto": up to
    `inline_max_dof` joints, per-subsystem calls beyond; the inverse dynamics up to
    `inline_dynamics_max_dof`, since its straight-line C stays small: about 370 lines per joint,
    4 s of `cc -O2` at 32 joints). Straight-line code is the faster form at every size measured
    (bench/side_by_side.py: the controller step about twice as fast as per-subsystem calls at
    16 and 32 joints), and at 32 joints the whole output takes about 50 s of codegen and
    `cc -O2` on a loaded 2-core machine, inside the 60 s budget of issue 15; beyond that, calls.
    `extra_cflags` and `cache_dir` go to the harness that compiles the emitted C
    (vdcgen.harness.compile_library). `real`: the C type the code computes in (`casadi_real`,
    vdcgen.scalar); the controller's bounds are derived from it when the graph is built."""
    inline: str = "auto"
    inline_max_dof: int = 32
    inline_dynamics_max_dof: int = 64
    extra_cflags: tuple[str, ...] = ()
    cache_dir: Path | None = None
    real: str = "double"
    target: str = "host"            # vdcgen.emit.targets: its CMake toolchain file is written too
    footprint: bool | None = None   # measure the stack and sizes on the target (vdcgen.emit.footprint);
                                    # None: on a board (every target but the host)

    def __post_init__(self):
        if self.inline not in INLINE_POLICIES:
            raise ValueError(f"inline must be one of {', '.join(INLINE_POLICIES)}, not {self.inline!r}")
        if self.real not in SCALARS:
            raise ValueError(f"real must be one of {', '.join(SCALARS)}, not {self.real!r}")
        from .targets import TARGETS
        if self.target not in TARGETS:
            raise ValueError(f"target must be one of {', '.join(TARGETS)}, not {self.target!r}")

    @property
    def measures_footprint(self) -> bool:
        return self.footprint if self.footprint is not None else self.target != "host"

    @property
    def scalar(self) -> Scalar:
        return SCALARS[self.real]

    def inlined(self, n_dof: int) -> bool:
        """Whether a machine of n_dof joints gets straight-line code."""
        return self.inline == "always" or (self.inline == "auto" and n_dof <= self.inline_max_dof)

    def dynamics_inlined(self, n_dof: int) -> bool:
        """Whether the inverse dynamics of a machine of n_dof joints gets straight-line code."""
        return self.inline == "always" or (self.inline == "auto" and n_dof <= self.inline_dynamics_max_dof)

    def composition(self, n_dof: int) -> str:
        """The manifest's `composition`: "inlined", "per-subsystem calls", or the mixed form."""
        if self.inlined(n_dof):
            return "inlined"
        if self.dynamics_inlined(n_dof):
            return "inverse dynamics inlined, the rest per-subsystem calls"
        return "per-subsystem calls"

    def build_options(self) -> dict:
        """Keyword arguments of vdcgen.harness.compile_library and Harness.from_sources."""
        return {"extra_flags": self.extra_cflags, "cache_dir": self.cache_dir}


def as_config(inline_or_config) -> EmitConfig:
    """An EmitConfig from itself or from an inline policy name."""
    if isinstance(inline_or_config, EmitConfig):
        return inline_or_config
    return EmitConfig(inline=inline_or_config or "auto")
