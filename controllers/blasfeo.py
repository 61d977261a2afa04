"""Which BLASFEO build the RTI's HPIPM runs on (``MPCConfig.blasfeo``).

BLASFEO (G. Frison et al., "BLASFEO: basic linear algebra subroutines for embedded
optimization", ACM TOMS 44(4), 2018) is the dense linear algebra under HPIPM, and it is
compiled for one instruction set at a time: its ``TARGET``. casadi's wheel, whose HPIPM
:mod:`controllers.hpipm_qp` links, ships the ``GENERIC`` target (plain C, 4x4 kernels), which
runs on any CPU; the acados wheel (``make acados``) ships ``X64_INTEL_HASWELL`` (AVX2 and FMA,
12x4 and 8x4 kernels), about twice as fast on the RTI's QPs. The choices:

* ``"casadi"`` (the default): casadi's HPIPM and BLASFEO as they ship -- every committed table.
* ``"acados"``: the acados extra's BLASFEO (:func:`controllers.acados_libs.blasfeo`), the
  linear algebra acados itself runs on.
* a path to a ``libblasfeo`` shared library, e.g. one built for your CPU (its headers in
  ``include/`` or ``include/blasfeo/include/`` beside or above it, as BLASFEO installs them).

For any but the first, :func:`hpipm_libraries` relinks a renamed copy of casadi's
``libhpipm.so`` to that BLASFEO (with ``patchelf``; a renamed copy of the BLASFEO too, so
that no two builds share a SONAME and each solver stays bound to its own in one process).
The HPIPM, its options and the QP are the same; the floats are not (other kernels, other
summation order). Before anything runs on it the build is checked: its ``blasfeo_common.h``
(the matrix and vector structs HPIPM was compiled against) must equal casadi's, and the CPU
must have the instruction sets it was built for.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
from pathlib import Path

import casadi as ca

from auv_gym._build import cache_dir, cache_folder, patchelf

__all__ = ["BUILTIN", "check_choice", "hpipm_libraries"]

#: The named builds; anything else must be a path to a BLASFEO shared library.
BUILTIN = ("casadi", "acados")
PATCHELF_HINT = "patchelf is needed to relink HPIPM to another BLASFEO: pip install patchelf"


def _casadi_root() -> Path:
    return Path(ca.__file__).resolve().parent


def check_choice(name: str, choice: str | os.PathLike[str]) -> None:
    """ValueError naming ``name`` unless ``choice`` is one of :data:`BUILTIN` or the path of
    an existing file."""
    if str(choice) in BUILTIN:
        return
    if not isinstance(choice, str | os.PathLike) or not Path(choice).is_file():
        raise ValueError(
            f"{name} must be one of {BUILTIN} or the path of a BLASFEO shared library, "
            f"got {choice!r}"
        )


def _headers(lib: Path) -> Path | None:
    """The folder holding ``blasfeo_common.h`` for the library ``lib``, where BLASFEO's
    install (``lib/``, ``include/`` or ``include/blasfeo/include/``) or casadi's wheel
    (``include/`` beside the library) puts it."""
    for folder in (lib.parent / "include", lib.parent.parent / "include"):
        for candidate in (folder, folder / "blasfeo" / "include"):
            if (candidate / "blasfeo_common.h").is_file():
                return candidate
    return None


def _header_lines(folder: Path) -> list[str]:
    """``blasfeo_common.h`` without its blank lines."""
    return [line for line in (folder / "blasfeo_common.h").read_text().splitlines() if line.strip()]


def _check(lib: Path, headers: Path | None) -> None:
    """RuntimeError unless casadi's HPIPM can run on the BLASFEO ``lib`` on this CPU."""
    ours = _casadi_root() / "include"
    if headers is None:
        raise RuntimeError(
            f"no blasfeo_common.h found for {lib} (looked in include/ and "
            "include/blasfeo/include/ beside and above it): its data structures cannot be "
            "checked against casadi's HPIPM"
        )
    if _header_lines(ours) != _header_lines(headers):
        raise RuntimeError(
            f"casadi's BLASFEO ({ours}) and {lib}'s ({headers}) differ in blasfeo_common.h: "
            "casadi's HPIPM cannot run on it; use MPCConfig.blasfeo='casadi'"
        )
    blasfeo = ctypes.CDLL(str(lib))
    try:
        needs_cpu = blasfeo.blasfeo_processor_cpu_features
        needs_name = blasfeo.blasfeo_processor_library_string
    except AttributeError as exc:
        raise RuntimeError(f"{lib} is not a BLASFEO library ({exc})") from None
    needs = ctypes.create_string_buffer(256)
    needs_name(needs)
    if not needs_cpu(ctypes.byref(ctypes.c_int(0))):
        raise RuntimeError(
            f"{lib} is built for{needs.value.decode()}, which this CPU lacks (it would stop "
            "the process with an illegal instruction): use MPCConfig.blasfeo='casadi'"
        )


def _run(*args: str) -> str:
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout


def _relinked(lib: Path, rename: bool) -> tuple[Path, Path]:
    """casadi's HPIPM relinked to the BLASFEO ``lib`` (itself copied under a SONAME of its
    own when ``rename``), made once in the build cache: ``(libhpipm, libblasfeo)``."""
    tool = patchelf()
    if tool is None:
        raise RuntimeError(PATCHELF_HINT)
    source = _casadi_root() / "libhpipm.so"
    where = b"" if rename else str(lib).encode()  # not copied: HPIPM's run path names it
    digest = hashlib.sha1(source.read_bytes() + lib.read_bytes() + where).hexdigest()[:12]
    name, hpipm = f"hpipm_on_blasfeo_{digest}", f"libhpipm_on_blasfeo_{digest}.so"
    # where HPIPM will find its BLASFEO at run time: the renamed copy, or lib itself
    blasfeo = cache_dir() / name / f"libblasfeo_{digest}.so" if rename else lib

    def fill(tmp: Path) -> None:
        if rename:
            shutil.copy2(lib, tmp / blasfeo.name)
            _run(tool, "--set-soname", blasfeo.name, str(tmp / blasfeo.name))
        target = tmp / hpipm
        shutil.copy2(source, target)
        args = [tool, "--set-soname", hpipm, "--set-rpath", str(blasfeo.parent)]
        for needed in _run(tool, "--print-needed", str(target)).split():
            if needed.startswith("libblasfeo"):
                args += ["--replace-needed", needed, blasfeo.name]
        _run(*args, str(target))

    return cache_folder(name, fill) / hpipm, blasfeo


def hpipm_libraries(choice: str | os.PathLike[str]) -> tuple[Path, Path]:
    """The HPIPM and BLASFEO shared libraries to link for ``choice`` (see the module
    docstring): casadi's own for ``"casadi"``, else casadi's HPIPM relinked.

    Raises:
        ValueError: ``choice`` is neither a named build nor an existing file.
        RuntimeError: the build cannot serve (acados or patchelf missing, headers that
            differ from casadi's, a CPU without its instruction sets), naming what is wrong.
    """
    check_choice("blasfeo", choice)
    root = _casadi_root()
    if str(choice) == "casadi":
        return root / "libhpipm.so", root / "libblasfeo.so"
    if str(choice) == "acados":
        from controllers.acados_libs import blasfeo

        lib, headers = blasfeo()  # already renamed in acados' shadow install
        _check(lib, headers)
        return _relinked(lib, rename=False)
    lib = Path(choice).resolve()
    _check(lib, _headers(lib))
    return _relinked(lib, rename=True)
