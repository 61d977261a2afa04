"""Build C sources into shared libraries at first use, cached by content hash.

One cache for every compiled piece of the project (the plant's hydrodynamics,
:mod:`auv_gym.native_plant`; the MPC's CasADi functions, :mod:`controllers.mpc`): a per-user
folder, created user-only, in which a library is loaded only if its SHA-256 matches the one
recorded when it was built (a shared, predictable location could be used to plant one).
Builds go to per-process temporary names and are renamed into place, so concurrent processes
never load a partial file.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from itertools import pairwise
from pathlib import Path

from auv_gym._validation import choice

__all__ = [
    "BACKENDS",
    "PYTHON_ROUNDING_FLAGS",
    "build_shared",
    "c_defines",
    "cache_dir",
    "compiler",
    "layout_slices",
    "resolve_backend",
]

#: What a compiled piece may run on -- the compiled twin, the Python reference, or ``"auto"``.
BACKENDS = ("auto", "native", "python")

#: Compiler flags of the compiled twins that must give their Python reference's floats.
PYTHON_ROUNDING_FLAGS = (
    "-O2",
    "-ffp-contract=off",  # no fused multiply-add
    "-fno-fast-math",
    "-fno-builtin-pow",  # gcc turns pow(x, 2.0) into x * x; Python's ** calls libm's pow
)


def resolve_backend(backend: str) -> str:
    """``backend`` checked against :data:`BACKENDS`; ``"auto"`` becomes what
    ``AUV_GYM_PHYSICS_BACKEND`` names (itself checked), ``"auto"`` when unset."""
    choice("backend", backend, BACKENDS)
    if backend == "auto":
        backend = os.environ.get("AUV_GYM_PHYSICS_BACKEND", "auto") or "auto"
        choice("AUV_GYM_PHYSICS_BACKEND", backend, BACKENDS)
    return backend


def twin_library(backend: str, library: Callable[[], ctypes.CDLL | None]) -> ctypes.CDLL | None:
    """The one selector of a compiled twin: ``library()`` (its compiled library) for the
    backends ``"native"`` and ``"auto"``, None for ``"python"`` -- and for ``"auto"`` when
    it cannot be built (no compiler, no writable cache: :func:`build_shared` has warned).

    Raises:
        RuntimeError: ``"native"`` asked for and the library cannot be built.
    """
    backend = resolve_backend(backend)
    if backend == "python":
        return None
    lib = library()
    if lib is None and backend == "native":
        raise RuntimeError(
            "backend='native' needs a C compiler and a writable build cache (see the "
            "warning above); use backend='python' or 'auto'"
        )
    return lib


def layout_slices(
    layout: Sequence[tuple[str, int]], contiguous: Sequence[Sequence[str]] = ()
) -> dict[str, slice]:
    """Slice of each ``(name, length)`` field of a flat float64 array, in order; a length of
    0 marks a last field that runs to the end of the array. Each group of ``contiguous``
    names must follow one another in that order (read or written as one block); a layout
    that breaks one raises ValueError."""
    out, at = {}, 0
    for name, size in layout:
        out[name] = slice(at, at + size) if size else slice(at, None)
        at += size
    for block in contiguous:
        for a, b in pairwise(block):
            if out[a].stop != out[b].start:
                raise ValueError(f"layout: {b} must follow {a} (they are one block)")
    return out


def load_twin(code: str, tag: str, entry: str, nargs: int, *, fallback: str) -> ctypes.CDLL | None:
    """A compiled twin's library (``auv_gym/native``): ``code`` built with
    :data:`PYTHON_ROUNDING_FLAGS` and libm, its entry point ``entry`` taking ``nargs``
    pointers and returning nothing; None without a compiler (the plant's library has
    warned) or when the build fails (``fallback``: see :func:`build_shared`)."""
    if compiler() is None:
        return None
    path = build_shared(code, tag, (*PYTHON_ROUNDING_FLAGS, "-lm"), fallback=fallback)
    if path is None:
        return None
    lib = ctypes.CDLL(str(path))
    function = getattr(lib, entry)
    function.restype = None
    function.argtypes = [ctypes.c_void_p] * nargs
    return lib


def c_defines(prefix: str, slices: dict[str, slice]) -> str:
    """``#define <prefix><NAME> <offset>`` lines for a C source sharing the array layout."""
    return "".join(f"#define {prefix}{name} {s.start}\n" for name, s in slices.items())


def cache_dir() -> Path:
    """Per-user cache of compiled code: ``$AUV_GYM_CACHE``, else
    ``$XDG_CACHE_HOME/auv_gym/build``, else ``~/.cache/auv_gym/build``."""
    if os.environ.get("AUV_GYM_CACHE"):
        return Path(os.environ["AUV_GYM_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "auv_gym" / "build"


def compiler() -> str | None:
    """The C compiler on PATH (``gcc``, else ``cc``), or None."""
    return shutil.which("gcc") or shutil.which("cc")


def patchelf() -> str | None:
    """``patchelf`` (edits the SONAME, dependencies and run path of a built library): on
    PATH, else beside the running interpreter (where the PyPI wheel puts it), or None."""
    beside = Path(sys.executable).parent / "patchelf"
    return shutil.which("patchelf") or (str(beside) if beside.is_file() else None)


def _ours_and_private(path: Path) -> bool:
    """True if ``path`` belongs to this user and nobody else may write it."""
    info = path.stat()
    if hasattr(os, "getuid") and info.st_uid != os.getuid():
        return False
    return not info.st_mode & 0o022


def _private_dir(path: Path) -> bool:
    """Create ``path`` user-only (0700) if needed; True if it is ours and not writable by
    others. A folder that others could write is refused, not repaired: whoever could write
    it may already have planted a library and its hash beside it."""
    try:
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
        if not _ours_and_private(path):
            return False
        probe = path / f".probe.{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError:
        return False
    return True


def _manifest(folder: Path) -> dict[str, str]:
    """SHA-256 of every file under ``folder`` but ``ready`` (relative path -> hex digest)."""
    return {
        str(p.relative_to(folder)): _sha256(p)
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != "ready"
    }


def _intact(folder: Path) -> bool:
    """A made cache folder as it was made: it, every folder and file in it ours and writable
    by no one else (no symlink), and each file the one its ``ready`` manifest hashed."""
    try:
        if folder.is_symlink() or not _ours_and_private(folder):
            return False
        for p in folder.rglob("*"):
            if p.is_symlink() or not _ours_and_private(p):
                return False
        recorded = json.loads((folder / "ready").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(recorded, dict) and recorded == _manifest(folder)


def cache_folder(name: str, fill: Callable[[Path], None]) -> Path:
    """The build cache's folder ``name``, made once: ``fill`` writes its contents into a
    per-process temporary folder (0700, its files made user-only), which is hashed into its
    ``ready`` manifest and renamed into place (a process that loses the race keeps the
    winner's). A folder is handed out again only while :func:`_intact` (ours, private and
    every file the one hashed); any other is removed and made again, never loaded.

    Raises:
        RuntimeError: the cache is not a private writable folder (what is loaded from it
            could be anyone's, as :func:`build_shared` refuses), or a changed folder cannot
            be removed.
    """
    cache = cache_dir()
    if not _private_dir(cache):
        raise RuntimeError(
            f"build cache {cache} is not a private writable folder (ours, writable by no one "
            "else): set AUV_GYM_CACHE to another folder"
        )
    folder = cache / name
    if folder.exists() or folder.is_symlink():
        if (folder / "ready").is_file() and _intact(folder):
            return folder
        # changed since it was made, not private, or from an older version without a
        # manifest: nothing in it is loaded; it is made again from our own sources
        try:
            if folder.is_symlink() or not folder.is_dir():
                folder.unlink()
            else:
                shutil.rmtree(folder)
        except OSError as exc:
            raise RuntimeError(
                f"build cache folder {folder} is not as it was made and cannot be removed "
                f"({exc}): delete it or set AUV_GYM_CACHE to another folder"
            ) from None
    tmp = cache / f"{name}.{os.getpid()}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(mode=0o700)
    tmp.chmod(0o700)  # whatever the umask
    fill(tmp)
    for p in tmp.rglob("*"):
        if not p.is_symlink():
            p.chmod(0o700 if p.is_dir() else (p.stat().st_mode & 0o700) | 0o400)
    (tmp / "ready").write_text(json.dumps(_manifest(tmp), sort_keys=True))
    (tmp / "ready").chmod(0o600)
    try:
        tmp.rename(folder)
    except OSError:  # another process finished first
        shutil.rmtree(tmp, ignore_errors=True)
    return folder


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _say(text: str) -> None:
    """Progress of a first-use compile, for a person at a terminal: written to stderr only
    when it is one (logs and captured output stay as they were)."""
    if sys.stderr is not None and sys.stderr.isatty():
        sys.stderr.write(text)
        sys.stderr.flush()


def build_shared(
    code: str, tag: str, flags: Sequence[str] = ("-O3",), *, fallback: str
) -> Path | None:
    """Path of the shared library built from the C source ``code`` (cached by the hash of the
    source and the flags), or None -- with a RuntimeWarning that ends with ``fallback`` (what
    the caller uses instead) -- when there is no compiler, the cache is not a private writable
    folder, or the build fails.

    Args:
        code: the complete C translation unit.
        tag: file-name stem of the library in the cache.
        flags: compiler flags (include and library paths included); ``-fPIC -shared`` are
            always added.
        fallback: what the caller falls back to, for the warning (e.g. "CasADi's virtual
            machine").
    """
    cc = compiler()
    if cc is None:
        return None
    flags = list(flags)
    digest = hashlib.sha1("\0".join([code, *flags]).encode()).hexdigest()[:16]
    cache = cache_dir()
    if not _private_dir(cache):
        warnings.warn(
            f"build cache {cache} is not a private writable folder (ours, writable by no one "
            f"else): using {fallback} (set AUV_GYM_CACHE to another folder)",
            RuntimeWarning,
            stacklevel=3,
        )
        return None
    lib = cache / f"{tag}_{digest}.so"
    stamp = lib.with_suffix(".sha256")
    if (
        lib.exists()
        and stamp.exists()
        and _ours_and_private(lib)
        and _ours_and_private(stamp)
        and stamp.read_text().strip() == _sha256(lib)
    ):
        return lib
    src = cache / f"{tag}_{digest}.{os.getpid()}.c"
    tmp = cache / f"{tag}_{digest}.{os.getpid()}.tmp"  # per process: no collisions
    start = time.perf_counter()
    _say(f"auv-gym: compiling {tag} once (cached in {cache}) ...")
    try:
        src.write_text(code)
        subprocess.run(
            [cc, "-fPIC", "-shared", str(src), "-o", str(tmp), *flags],
            check=True,
            capture_output=True,
            timeout=300,
        )
        _say(f" {time.perf_counter() - start:.1f} s\n")
        stamp_tmp = stamp.with_name(f"{stamp.name}.{os.getpid()}.tmp")
        stamp_tmp.write_text(_sha256(tmp))
        tmp.replace(lib)  # atomic: concurrent processes never load a partial file
        stamp_tmp.replace(stamp)
    except (subprocess.SubprocessError, OSError) as exc:
        _say(" failed\n")
        detail = getattr(exc, "stderr", b"") or b""
        warnings.warn(
            f"compiling {tag} failed ({exc}{': ' + detail.decode()[-500:] if detail else ''}): "
            f"using {fallback}",
            RuntimeWarning,
            stacklevel=3,
        )
        tmp.unlink(missing_ok=True)
        return None
    finally:
        src.unlink(missing_ok=True)
    return lib
