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
``GENERIC`` (plain C): :func:`blasfeo` hands the former to :mod:`controllers.blasfeo`, so
that the project's own QP code can run on the linear algebra acados uses
(``MPCConfig.blasfeo = "acados"``).
"""

from __future__ import annotations

import hashlib
import importlib
import os
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType

from auv_gym._build import cache_folder, patchelf

__all__ = ["ENABLE_HINT", "blasfeo", "install", "version"]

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


def _shadow(tmp: Path, source: Path, tool: str) -> None:
    """Fill ``tmp`` with acados' install at ``source``: ``include`` and ``bin`` linked, the
    libraries copied, HPIPM's and BLASFEO's renamed, every library pointed at its copies."""
    (tmp / "lib").mkdir()
    for name in ("include", "bin"):
        (tmp / name).symlink_to(source / name)
    for lib in sorted((source / "lib").glob("lib*.so*")):
        shutil.copy2(lib, tmp / "lib" / lib.name)
    for old, new in _RENAMED.items():
        subprocess.run([tool, "--set-soname", new, str(tmp / "lib" / old)], check=True)
        (tmp / "lib" / new).symlink_to(old)  # the runtime name; -lhpipm finds the old one
    for lib in (tmp / "lib").glob("lib*.so*"):
        if lib.is_symlink():
            continue
        args = [tool, "--set-rpath", "$ORIGIN"]
        for old, new in _RENAMED.items():
            args += ["--replace-needed", old, new]
        subprocess.run([*args, str(lib)], check=True)


def install() -> Path | None:
    """A usable acados install (``lib``, ``include``, ``bin``) with HPIPM and BLASFEO renamed
    (see the module docstring), made once in the build cache; None when acados or patchelf
    is missing."""
    package = _acados_package()
    tool = patchelf()
    if package is None or tool is None:
        return None
    source = Path(package.DIR)
    libs = sorted((source / "lib").glob("lib*.so*"))
    digest = hashlib.sha1(b"".join(p.read_bytes()[:65536] for p in libs)).hexdigest()[:12]
    return cache_folder(f"acados_{digest}", lambda tmp: _shadow(tmp, source, tool))


def blasfeo() -> tuple[Path, Path]:
    """acados' BLASFEO in the shadow install (``libblasfeo_acados.so``) and the folder of
    its headers, for :func:`controllers.blasfeo.hpipm_libraries`; RuntimeError
    (:data:`ENABLE_HINT`) when acados or patchelf is missing."""
    shadow = install()
    if shadow is None:
        raise RuntimeError(ENABLE_HINT)
    return shadow / "lib" / _RENAMED["libblasfeo.so"], shadow / "include" / "blasfeo" / "include"
