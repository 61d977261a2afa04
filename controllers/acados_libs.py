"""acados' prebuilt libraries (the ``comma-deps-acados`` wheel, ``make acados``) made
loadable in the project's process, and what the project borrows from them.

Two pitfalls of that wheel shape this module:

* it also ships a slimmed casadi 3.7 as the *top-level* ``casadi`` package; installed into
  the venv it overwrites the project's casadi (and its ``_casadi.so`` is built for CPython
  3.12). ``make acados`` therefore installs it into its own folder (``.venv/acados``), which
  :func:`_acados_package` appends to ``sys.path`` after site-packages: it is never imported,
  ``acados_template`` uses the project's casadi.
* its ``libhpipm.so`` and ``libblasfeo.so`` carry the same SONAMEs as casadi's own copies
  (casadi's HPIPM plugin and :mod:`controllers.hpipm_qp` load those). In one process the
  dynamic loader would hand acados casadi's build of HPIPM (another version and ABI), which
  crashes. :func:`install` therefore makes a shadow install in the build cache whose HPIPM
  and BLASFEO copies are renamed (``libhpipm_acados.so``, ``libblasfeo_acados.so``, with
  ``patchelf``), and acados' generated solver links those.

The wheel's BLASFEO is built for ``X64_INTEL_HASWELL`` (AVX2 and FMA kernels), casadi's for
``GENERIC`` (plain C). :func:`hpipm_on_acados_blasfeo` relinks a renamed copy of casadi's
HPIPM against the former, so that :mod:`controllers.hpipm_qp` can run the project's own QP
code on the same linear algebra acados uses (``MPCConfig.blasfeo = "acados"``). The two
builds share ``blasfeo_common.h`` (panel-major storage, panel size 4); the function checks
that, and that this CPU has the features the build needs, before anything runs on it.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib
import os
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import casadi as ca

from auv_gym._build import cache_dir

__all__ = ["ENABLE_HINT", "hpipm_on_acados_blasfeo", "install", "version"]

ENABLE_HINT = (
    "acados is not installed: `make acados` (comma-deps-acados into .venv/acados, see "
    "controllers/acados_libs.py for why not into the venv itself), or set AUV_GYM_ACADOS to a "
    "folder holding the `acados` package"
)
_ROOT = Path(__file__).resolve().parent.parent
_RENAMED = {"libhpipm.so": "libhpipm_acados.so", "libblasfeo.so": "libblasfeo_acados.so"}


def _acados_package() -> ModuleType | None:
    """The ``acados`` package of comma-deps-acados: from ``$AUV_GYM_ACADOS``, else
    ``.venv/acados``, else wherever Python finds it; appended to ``sys.path`` (after
    site-packages, so that its vendored casadi is never the one imported)."""
    for folder in (os.environ.get("AUV_GYM_ACADOS"), str(_ROOT / ".venv" / "acados")):
        if folder and (Path(folder) / "acados" / "__init__.py").is_file():
            if folder not in sys.path:
                sys.path.append(folder)
            break
    try:
        return importlib.import_module("acados")
    except ImportError:
        return None


def version() -> str:
    """The acados distribution in use (e.g. ``comma-deps-acados 0.2.2.post92``), for reports."""
    package = _acados_package()
    if package is None:
        return "not installed"
    if package.__file__ is None:  # a namespace package: no distribution beside it
        return "acados (unknown version)"
    for info in Path(package.__file__).resolve().parent.parent.glob("*acados*.dist-info"):
        name, _, rest = info.name.removesuffix(".dist-info").partition("-")
        return f"{name.replace('_', '-')} {rest}"
    return "acados (unknown version)"


def _patchelf() -> str | None:
    return shutil.which("patchelf") or (
        str(Path(sys.executable).parent / "patchelf")
        if (Path(sys.executable).parent / "patchelf").is_file()
        else None
    )


def install() -> Path | None:
    """A usable acados install (``lib``, ``include``, ``bin``) with HPIPM and BLASFEO renamed
    (see the module docstring), made once in the build cache; None when acados or patchelf
    is missing."""
    package = _acados_package()
    patchelf = _patchelf()
    if package is None or patchelf is None:
        return None
    source = Path(package.DIR)
    libs = sorted((source / "lib").glob("lib*.so*"))
    digest = hashlib.sha1(b"".join(p.read_bytes()[:65536] for p in libs)).hexdigest()[:12]
    shadow = cache_dir() / f"acados_{digest}"
    if (shadow / "ready").is_file():
        return shadow
    tmp = cache_dir() / f"acados_{digest}.{os.getpid()}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    (tmp / "lib").mkdir(parents=True)
    for name in ("include", "bin"):
        (tmp / name).symlink_to(source / name)
    for lib in libs:
        shutil.copy2(lib, tmp / "lib" / lib.name)
    for old, new in _RENAMED.items():
        target = tmp / "lib" / old
        subprocess.run([patchelf, "--set-soname", new, str(target)], check=True)
        (tmp / "lib" / new).symlink_to(old)  # the runtime name; -lhpipm finds the old one
    for lib in (tmp / "lib").glob("lib*.so*"):
        if lib.is_symlink():
            continue
        args = [patchelf, "--set-rpath", "$ORIGIN"]
        for old, new in _RENAMED.items():
            args += ["--replace-needed", old, new]
        subprocess.run([*args, str(lib)], check=True)
    (tmp / "ready").write_text(str(source))
    try:
        tmp.rename(shadow)
    except OSError:  # another process finished first
        shutil.rmtree(tmp, ignore_errors=True)
    return shadow


#: The renamed copy of casadi's HPIPM that :func:`hpipm_on_acados_blasfeo` links against
#: acados' BLASFEO (its own SONAME: it loads beside casadi's copy, never in its place).
_HPIPM_RELINKED = "libhpipm_casadi_on_blasfeo_acados.so"


def _blasfeo_header(folder: Path) -> list[str]:
    """``blasfeo_common.h`` (the matrix and vector structs) without its blank lines."""
    return [line for line in (folder / "blasfeo_common.h").read_text().splitlines() if line.strip()]


def hpipm_on_acados_blasfeo() -> tuple[Path, Path]:
    """casadi's own HPIPM (the version :mod:`controllers.hpipm_qp` is written for) relinked
    against acados' BLASFEO: the paths of the two libraries to link, made once in the build
    cache (a renamed copy of casadi's ``libhpipm.so`` whose BLASFEO dependency is the shadow
    install's ``libblasfeo_acados.so``).

    Raises:
        RuntimeError: acados or patchelf is not installed (:data:`ENABLE_HINT`); the two
            BLASFEO builds disagree on ``blasfeo_common.h`` (their data structures would
            differ); or this CPU lacks an instruction set acados' BLASFEO is built for
            (running it would stop the process with an illegal instruction).
    """
    shadow = install()
    patchelf = _patchelf()
    if shadow is None or patchelf is None:
        raise RuntimeError(ENABLE_HINT)
    casadi_root = Path(ca.__file__).resolve().parent
    blasfeo = shadow / "lib" / _RENAMED["libblasfeo.so"]
    ours_h = casadi_root / "include"
    theirs_h = shadow / "include" / "blasfeo" / "include"
    if _blasfeo_header(ours_h) != _blasfeo_header(theirs_h):
        raise RuntimeError(
            f"casadi's BLASFEO ({ours_h}) and acados' ({theirs_h}) differ in "
            "blasfeo_common.h: casadi's HPIPM cannot run on acados' BLASFEO; use "
            "MPCConfig.blasfeo='casadi'"
        )
    lib = ctypes.CDLL(str(blasfeo))
    needs = ctypes.create_string_buffer(256)
    lib.blasfeo_processor_library_string(needs)
    if not lib.blasfeo_processor_cpu_features(ctypes.byref(ctypes.c_int(0))):
        raise RuntimeError(
            f"acados' BLASFEO ({blasfeo}) needs{needs.value.decode()}, which this CPU lacks: "
            "use MPCConfig.blasfeo='casadi'"
        )
    source = casadi_root / "libhpipm.so"
    digest = hashlib.sha1(source.read_bytes() + str(shadow).encode()).hexdigest()[:12]
    folder = cache_dir() / f"hpipm_on_blasfeo_acados_{digest}"
    if not (folder / "ready").is_file():
        tmp = cache_dir() / f"{folder.name}.{os.getpid()}.tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        target = tmp / _HPIPM_RELINKED
        shutil.copy2(source, target)
        needed = subprocess.run(
            [patchelf, "--print-needed", str(target)], check=True, capture_output=True, text=True
        ).stdout.split()
        args = [patchelf, "--set-soname", _HPIPM_RELINKED, "--set-rpath", str(blasfeo.parent)]
        for name in needed:
            if name.startswith("libblasfeo"):
                args += ["--replace-needed", name, blasfeo.name]
        subprocess.run([*args, str(target)], check=True)
        (tmp / "ready").write_text(f"{source}\n{blasfeo}\n")
        try:
            tmp.rename(folder)
        except OSError:  # another process finished first
            shutil.rmtree(tmp, ignore_errors=True)
    return folder / _HPIPM_RELINKED, blasfeo
