"""Output paths that never lose data: path checks, atomic files, owned directories.

Every command that writes uses these:

- `check_file_path` / `check_dir_path` fail early, in one line (exit 2), on a path of the wrong
  kind (a directory where a file is expected, or the other way round) or one that cannot be created.
- `atomic_write` writes a single file to a temporary sibling and renames it over the target: a
  reader, or a kill, sees the old file or the new one, never half of either.
- An *owned directory* holds a marker (compile: manifest.json; simulate and demo: outputs.json)
  that lists what vdcgen wrote. `check_owned` refuses a directory holding anything else, naming
  it; `claim_dir` records the entries a command is about to write; `replace_dir` builds a new
  directory beside the old one and swaps it in crash-safely.

Temporary siblings are named `.<name>.tmp-<pid>-<hex8>` (`.<name>.old-<pid>-<hex8>` in the
fallback swap). A later run removes those whose process is gone and restores an old output that a
kill left without its directory. Nothing else next to an output is ever touched.
"""
from __future__ import annotations

import ctypes
import errno
import functools
import json
import os
import re
import secrets
import shutil
import stat
import sys
from pathlib import Path
from typing import Callable, Iterable

from . import __version__
from .errors import VdcgenError

FORCE_HINT = "use --force to replace it"


class OutputPathError(VdcgenError):
    """An output path of the wrong kind, that cannot be written, or that holds data vdcgen did not write."""

    exit_code = 2

    def __init__(self, path, problem: str, expected: str | None = None, hint: str | None = None):
        self.path = os.fspath(path)
        msg = f"{self.path}: {problem}"
        if expected:
            msg += f"; expected {expected}"
        if hint:
            msg += f" ({hint})"
        super().__init__(msg)


# ---------------------------------------------------------------- path checks
def _real(path) -> Path:
    """The directory path operations act on: absolute, symlinks resolved (an output directory the
    user names through a symlink is written through; the entries in it never are)."""
    return Path(os.path.realpath(path))


def _real_file(path) -> Path:
    """The file path operations act on: its directory resolved, its own name kept, so that a
    symlink there is replaced by the new file and its target is never written."""
    p = Path(os.path.abspath(path))
    return Path(os.path.realpath(p.parent)) / p.name


def _check_parent(shown, real: Path) -> None:
    """The parent of `real` exists as a writable directory, or can be created."""
    anc = real.parent
    while not os.path.lexists(anc):
        anc = anc.parent
    if not anc.is_dir():
        raise OutputPathError(shown, f"cannot be created: {anc} is a file", "a path whose parents are directories")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise OutputPathError(shown, f"cannot be created: {anc} is not writable", "a writable location")


def _is_device(path: str) -> bool:
    """An existing path that is neither a file nor a directory: /dev/null, /dev/stdout, a FIFO.
    Through a symlink only under /dev (/dev/stdout, /dev/fd/1): a link elsewhere is replaced."""
    if os.path.islink(path) and not os.path.abspath(path).startswith("/dev/"):
        return False
    return os.path.exists(path) and not os.path.isfile(path) and not os.path.isdir(path)


def check_file_path(path, what: str = "the output") -> Path:
    """Fail (exit 2) unless `path` can become a file. Returns the real path."""
    shown = os.fspath(path)
    if _is_device(shown):
        return Path(shown)
    real = _real_file(shown)
    if real.is_dir() and not real.is_symlink():
        raise OutputPathError(shown, "is a directory", f"a file path for {what}")
    if shown.endswith("/"):
        raise OutputPathError(shown, "ends with '/', so it names a directory", f"a file path for {what}")
    _check_parent(shown, real)
    return real


def check_dir_path(path, what: str = "the output") -> Path:
    """Fail (exit 2) unless `path` is a directory or can become one. Returns the real path."""
    shown = os.fspath(path)
    real = _real(shown)
    if os.path.lexists(real) and not real.is_dir():
        raise OutputPathError(shown, "is a file", f"a directory for {what}")
    if real.parent == real:
        raise OutputPathError(shown, "is the root directory", f"a directory for {what}")
    _check_parent(shown, real)
    return real


def probe_writable(path) -> None:
    """Fail (exit 2) unless a directory can be made where `path` would go: a probe directory made
    and removed in its nearest existing ancestor (for a check before minutes of work)."""
    import tempfile
    shown = os.fspath(path)
    d = _real(shown)
    while not os.path.lexists(d) and d.parent != d:
        d = d.parent
    if d.is_dir():
        try:
            os.rmdir(tempfile.mkdtemp(prefix=".vdcgen-probe-", dir=d))
        except OSError as err:
            raise _path_error(shown, err) from None


def _path_error(shown, err: OSError) -> OutputPathError:
    return OutputPathError(shown, f"cannot be written ({err.strerror or err})", "a writable location")


def _mkdirs(shown, d: Path) -> None:
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputPathError(shown, f"cannot create {d} ({err.strerror or err})", "a writable location") from None


# ---------------------------------------------------------------- temporary siblings
_TEMP = re.compile(r"\.(.+)\.(tmp|old)-(\d+)-[0-9a-f]{8}")      # exactly what _sibling makes


def _sibling(real: Path, kind: str) -> Path:
    return real.with_name(f".{real.name}.{kind}-{os.getpid()}-{secrets.token_hex(4)}")


def _temp_base(name: str) -> str | None:
    """'x' for a vdcgen temporary sibling '.x.tmp-PID-hex' of x, else None."""
    m = _TEMP.fullmatch(name)
    return m[1] if m else None


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:          # someone else's live process
        return True
    except (OverflowError, OSError):
        return False
    return True


def _stale_siblings(real: Path) -> list[tuple[Path, str]]:
    """(path, 'tmp' | 'old') of the vdcgen temporaries next to `real` whose process is gone."""
    try:
        names = os.listdir(real.parent)
    except OSError:
        return []
    out = []
    for n in names:
        m = _TEMP.fullmatch(n)
        if m and m[1] == real.name and not _alive(int(m[3])):
            out.append((real.parent / n, m[2]))
    return out


def _remove(p: Path) -> None:
    if p.is_dir() and not p.is_symlink():
        shutil.rmtree(p, ignore_errors=True)
    else:
        try:
            p.unlink()
        except FileNotFoundError:
            pass


def recover(path, marker: str | None = None) -> None:
    """Tidy up after killed runs: if `path` is missing but a complete old output of a dead run
    survives, move it back; then remove every dead run's temporaries next to `path`."""
    real = _real_file(path)
    stale = _stale_siblings(real)
    if marker and not os.path.lexists(real):
        olds = [p for p, kind in stale if kind == "old" and is_complete(p, marker)]
        if olds:
            os.rename(max(olds, key=lambda p: p.stat().st_mtime), real)
    for p, _ in stale:
        if os.path.lexists(p):
            _remove(p)


# ---------------------------------------------------------------- single files
def atomic_write(path, data: str | bytes, what: str = "the output") -> Path:
    """Write `data` to `path` through a temporary sibling and os.replace. A file the user named is
    replaced (keeping its permissions); a symlink is replaced by the file, its target left alone;
    a device such as /dev/stdout is written directly."""
    shown = os.fspath(path)
    real = check_file_path(shown, what)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    if _is_device(shown):
        with open(shown, "wb") as f:
            f.write(raw)
        return real
    _mkdirs(shown, real.parent)
    recover(real)
    tmp = _sibling(real, "tmp")
    try:
        with open(tmp, "xb") as f:
            f.write(raw)
        if real.is_file() and not real.is_symlink():
            os.chmod(tmp, stat.S_IMODE(real.stat().st_mode))
        os.replace(tmp, real)
    except BaseException as exc:
        _remove(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, BrokenPipeError):
            raise _path_error(shown, exc) from None
        raise
    return real


# ---------------------------------------------------------------- owned directories
def read_marker(d: Path, marker: str) -> dict | None:
    """The marker document in `d` if it is a vdcgen one: {"generator": "vdcgen …", "files": [...]}."""
    try:
        doc = json.loads((Path(d) / marker).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or not str(doc.get("generator", "")).startswith("vdcgen"):
        return None
    lists = [doc.get("files"), doc.get("build_products", [])]
    if not all(isinstance(v, list) and all(isinstance(x, str) for x in v) for v in lists):
        return None
    return doc


def owned_names(doc: dict | None, marker: str) -> set[str]:
    """What a marker says vdcgen wrote: its files, the products of building them, itself."""
    if doc is None:
        return set()
    return set(doc["files"]) | set(doc.get("build_products", [])) | {marker}


def is_complete(d: Path, marker: str) -> bool:
    """`d` holds every file its marker lists."""
    doc = read_marker(d, marker)
    return doc is not None and all(os.path.lexists(Path(d) / f) for f in doc["files"])


def check_owned(path, marker: str, force: bool = False, only: Iterable[str] | None = None,
                hint: str = FORCE_HINT) -> None:
    """Fail (exit 2), naming the entry, if the directory holds something vdcgen did not write.

    Absent and empty directories pass, and so does one whose marker lists every entry. With
    `only`, just those names are checked: the caller writes them and leaves the rest alone."""
    real = check_dir_path(path)
    if force or not real.is_dir():
        return
    owned = owned_names(read_marker(real, marker), marker)
    names = sorted(os.listdir(real)) if only is None else sorted(n for n in only if os.path.lexists(real / n))
    foreign = [n for n in names if (n not in owned and _temp_base(n) not in owned) or os.path.islink(real / n)]
    if not foreign:
        return
    if only is None:
        expected = "an absent or empty directory or a previous vdcgen output"
    else:
        expected = f"no '{foreign[0]}' there, or one that vdcgen wrote"
    what = "a symlink vdcgen did not create" if os.path.islink(real / foreign[0]) else "which vdcgen did not write"
    raise OutputPathError(path, f"holds '{foreign[0]}', {what}", expected, hint)


def claim_dir(path, marker: str, names: Iterable[str], force: bool = False, exclusive: bool = True) -> Path:
    """Make `path` a directory vdcgen may write `names` into, and record them in its marker first,
    so that a run killed halfway still leaves a directory the next run accepts.

    `exclusive`: every entry must be vdcgen's (simulate --out); otherwise only `names` are checked
    and other entries are left alone (demo --out, which shares report/ with other commands)."""
    names = set(names)
    hint = "use --force to write into it anyway" if exclusive else "use --force to overwrite it"
    check_owned(path, marker, force, None if exclusive else names, hint)
    real = _real(path)
    _mkdirs(path, real)
    for n in names:                     # --force: a symlink where an output goes is replaced, not followed
        if os.path.islink(real / n):
            _fs(path, os.unlink, real / n)
    kept = owned_names(read_marker(real, marker), marker) & set(os.listdir(real))
    write_marker(real, marker, names | kept)
    return real


def write_marker(d: Path, marker: str, names: Iterable[str]) -> None:
    doc = {"generator": f"vdcgen {__version__}", "files": sorted(set(names) | {marker})}
    atomic_write(Path(d) / marker, json.dumps(doc, indent=2) + "\n")


def replace_dir(path, build: Callable[[Path], None], marker: str, force: bool = False) -> Path:
    """Run `build(tmp)` in a fresh temporary sibling of `path`, then swap it in for `path`.

    `path` must be absent, empty or a previous vdcgen output (its `marker` lists every entry),
    unless `force`. On Linux the swap is one atomic exchange, so after a SIGKILL at any moment
    `path` is the complete old output or the complete new one. Elsewhere it is two renames; a kill
    between them leaves `.name.old-*`, which the next run (`recover`) moves back. On any failure
    the old output stays and the temporary is removed."""
    shown = os.fspath(path)
    real = check_dir_path(shown)
    if Path.cwd().is_relative_to(real):
        raise OutputPathError(shown, "is the current directory or holds it",
                              "an output directory elsewhere (the swap would move it from under you)")
    _mkdirs(shown, real.parent)
    _fs(shown, recover, real, marker)
    check_owned(shown, marker, force)
    tmp = _sibling(real, "tmp")
    try:
        _fs(shown, os.mkdir, tmp)
        _fs(shown, build, tmp)
        check_owned(shown, marker, force)    # again: the directory may have changed meanwhile
        _fs(shown, _swap, tmp, real)
    finally:
        if os.path.lexists(tmp):             # a failed build, or (after an exchange) the old output
            _remove(tmp)
    return real


def carry_foreign(path, tmp: Path, marker: str, written: Iterable[str]) -> list[str]:
    """Into the new directory `tmp`, the entries of the old output `path` that vdcgen did not write
    (only with --force do they get past check_owned) and that the run does not write (`written`):
    hard links where the file system allows, else copies; symlinks as symlinks. So `replace_dir`
    keeps them, as writing into `path` would."""
    real = _real(path)
    if not real.is_dir():
        return []
    skip = owned_names(read_marker(real, marker), marker) | set(written) | {marker}
    names = [n for n in sorted(os.listdir(real)) if n not in skip and _temp_base(n) is None]
    for n in names:
        src, dst = real / n, tmp / n
        if os.path.islink(src):
            os.symlink(os.readlink(src), dst)
        elif src.is_dir():
            shutil.copytree(src, dst, symlinks=True, copy_function=_link_or_copy)
        else:
            _link_or_copy(src, dst)
    return names


def _link_or_copy(src, dst) -> None:
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _fs(shown, fn, *args):
    """fn(*args), an OSError turned into a one-line OutputPathError naming `shown`."""
    try:
        return fn(*args)
    except BrokenPipeError:
        raise
    except OSError as err:
        raise _path_error(shown, err) from None


def _swap(tmp: Path, real: Path) -> None:
    if not os.path.lexists(real):
        os.rename(tmp, real)
        return
    if _exchange(tmp, real):
        return
    old = _sibling(real, "old")
    os.rename(real, old)
    try:
        os.rename(tmp, real)
    except BaseException:
        os.rename(old, real)
        raise
    _remove(old)


_AT_FDCWD, _RENAME_EXCHANGE = -100, 2


@functools.cache
def _renameat2():
    if not sys.platform.startswith("linux"):
        return None
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    return fn


def _exchange(a: Path, b: Path) -> bool:
    """Swap two existing paths atomically (Linux renameat2 RENAME_EXCHANGE); False if unsupported."""
    fn = _renameat2()
    if fn is None:
        return False
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))
