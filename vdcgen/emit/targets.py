"""The boards the emitted C is built for: one `Target` per kind, with its compiler, flags, scalar
type and emulator (issue 25).

- `host`: the machine's own cc, double.
- `armhf`: 32-bit ARM Linux (Debian's gcc-arm-linux-gnueabihf), double, run under qemu-user.
- `cortex-m4f`: a Cortex-M4 with its single-precision FPU (Debian's gcc-arm-none-eabi and
  libnewlib-arm-none-eabi), float, bare metal.

`vdcgen compile --target T` writes `toolchain-T.cmake` next to the sources: the CMake toolchain
file of that compiler and its flags (`cmake -DCMAKE_TOOLCHAIN_FILE=toolchain-T.cmake`). Every
target compiles with `-ffp-contract=off`, so that no compiler fuses a multiply and an add where
another does not: the same replay gives the same commands on every double target.
"""
from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

from .render import render


@dataclass(frozen=True)
class Target:
    name: str
    cc: str                          # the compiler's command
    flags: tuple[str, ...]           # beyond -std=c99 and the optimisation
    real: str                        # the scalar type it runs (vdcgen.scalar)
    system: str | None               # CMAKE_SYSTEM_NAME (None: the host's)
    processor: str | None
    runner: tuple[str, ...] = ()     # the emulator that runs a program built for it
    static: bool = False             # link statically (no target libc under the emulator)
    packages: tuple[str, ...] = ()   # Debian's packages of the compiler and the emulator
    libc: str | None = None          # the target C library's math.h (a package without a command)

    def missing(self) -> str | None:
        """Why this target cannot be built and run here (None: it can)."""
        for tool in (self.cc, *self.runner[:1]):
            if shutil.which(tool) is None:
                pkgs = " ".join(self.packages)
                return f"{tool} not found (Debian: apt-get install {pkgs}; make setup-targets)"
        if self.libc is not None and not Path(self.libc).exists():
            return f"{self.libc} not found (Debian: apt-get install {' '.join(self.packages)}; make setup-targets)"
        return None


COMMON = ("-ffp-contract=off",)
TARGETS = {t.name: t for t in (
    Target("host", "cc", COMMON, "double", None, None),
    Target("armhf", "arm-linux-gnueabihf-gcc", COMMON, "double", "Linux", "arm", ("qemu-arm",), True,
           ("gcc-arm-linux-gnueabihf", "libc6-dev-armhf-cross", "qemu-user"), "/usr/arm-linux-gnueabihf/include/math.h"),
    Target("cortex-m4f", "arm-none-eabi-gcc",
           ("-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-mthumb", *COMMON), "float", "Generic",
           "cortex-m4", ("qemu-system-arm",), True,
           ("gcc-arm-none-eabi", "libnewlib-arm-none-eabi", "qemu-system-arm"), "/usr/lib/arm-none-eabi/include/math.h"),
)}


BOARDS = Path(__file__).resolve().parent / "boards"
# the emulated Cortex-M4F: QEMU's mps2-an386 with semihosting (stdio and files through QEMU)
MPS2_AN386 = {"machine": ("qemu-system-arm", "-M", "mps2-an386", "-nographic", "-semihosting-config",
                          "enable=on,target=native", "-kernel"),
              "startup": BOARDS / "mps2_an386" / "startup.c", "linker_script": BOARDS / "mps2_an386" / "an386.ld",
              "link": ("--specs=rdimon.specs", "-nostartfiles")}


def target(name: str) -> Target:
    return TARGETS[name]


def toolchain_file(t: Target, real: str | None = None) -> str:
    """The CMake toolchain file of target t (vdcgen/emit/templates/toolchain.cmake.in) for code in
    the type `real` (default: the target's)."""
    return render("toolchain.cmake.in", target=t.name, real=real or t.real, cross=t.system is not None,
                  system=t.system, processor=t.processor, cc=t.cc,
                  bare_metal=t.system == "Generic",   # no program links without a board's start-up
                  flags=" ".join(("-std=c99", *t.flags)))
