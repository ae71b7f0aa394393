"""One emit configuration: how whole-machine functions are composed, and how the harness builds them."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

INLINE_POLICIES = ("auto", "always", "never")


@dataclass(frozen=True)
class EmitConfig:
    """`inline`: expand whole-machine functions into straight-line code ("auto": up to
    `inline_max_dof` joints, per-subsystem calls beyond). `extra_cflags` and `cache_dir` go to the
    harness that compiles the emitted C (vdcgen.harness.compile_library)."""
    inline: str = "auto"
    inline_max_dof: int = 8
    extra_cflags: tuple[str, ...] = ()
    cache_dir: Path | None = None

    def __post_init__(self):
        if self.inline not in INLINE_POLICIES:
            raise ValueError(f"inline must be one of {', '.join(INLINE_POLICIES)}, not {self.inline!r}")

    def inlined(self, n_dof: int) -> bool:
        """Whether a machine of n_dof joints gets straight-line code."""
        return self.inline == "always" or (self.inline == "auto" and n_dof <= self.inline_max_dof)

    def build_options(self) -> dict:
        """Keyword arguments of vdcgen.harness.compile_library and Harness.from_sources."""
        return {"extra_flags": self.extra_cflags, "cache_dir": self.cache_dir}


def as_config(inline_or_config) -> EmitConfig:
    """An EmitConfig from itself or from an inline policy name."""
    if isinstance(inline_or_config, EmitConfig):
        return inline_or_config
    return EmitConfig(inline=inline_or_config or "auto")
