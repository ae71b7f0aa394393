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


def resolve(spec, inline: str = "auto", real: str | None = None, target: str | None = None,
            footprint: bool | None = None) -> EmitConfig:
    """The emit configuration of `vdcgen compile`: each option as the command gives it, else as the
    spec's `emit:` section does, else the default (the host; the target's type). A board the spec
    names that vdcgen does not know is the spec's error, at its line."""
    from .targets import TARGETS
    if target is None and spec.emit.target is not None:
        target = spec.emit.target
        if target not in TARGETS:
            raise spec.error("emit.target", f"{target!r} is not a board vdcgen knows", "one of " + ", ".join(TARGETS))
    target = target or "host"
    cfg = EmitConfig(inline=inline, real=real or spec.emit.real or TARGETS[target].real, target=target,
                     footprint=footprint if footprint is not None else spec.emit.footprint)
    if cfg.measures_footprint and cfg.real == "double" and TARGETS[target].real == "float":
        from ..errors import SpecError
        where = (spec.file, "emit.real", spec.line("emit.real")) if real is None else ("vdcgen compile", "--real", None)
        raise SpecError(where[0], where[1], f"double on {target}, whose FPU is single precision: its arithmetic "
                        "would be libgcc's software routines, whose stack the footprint does not bound",
                        "float, or no footprint (--no-footprint, emit.footprint: false)", where[2])
    return cfg


def check_representable(spec, scalar: Scalar) -> None:
    """Refuse a spec value the type cannot hold as it is: every number of the spec (parsed, so
    already within ±MAX_MAGNITUDE, vdcgen.guards) that is not 0 must be at least the type's
    smallest normal value, or its literal would be a subnormal with fewer digits, or 0."""
    import dataclasses

    def walk(v, path: str) -> None:
        if dataclasses.is_dataclass(v):
            for f in dataclasses.fields(v):
                if f.name not in ("lines", "file", "source_sha256"):
                    walk(getattr(v, f.name), f"{path}.{f.name}" if path else f.name)
        elif isinstance(v, (tuple, list)):
            for i, x in enumerate(v):
                walk(x, f"{path}[{i}]")
        elif isinstance(v, float) and v != 0.0 and abs(v) < scalar.tiny:
            raise spec.error(path, f"{v:g} is below {scalar.name}'s smallest normal value {scalar.tiny:g}",
                             f"0 or a magnitude of at least {scalar.tiny:g} for a {scalar.name} build")
    walk(spec, "")


def as_config(inline_or_config) -> EmitConfig:
    """An EmitConfig from itself or from an inline policy name."""
    if isinstance(inline_or_config, EmitConfig):
        return inline_or_config
    return EmitConfig(inline=inline_or_config or "auto")
