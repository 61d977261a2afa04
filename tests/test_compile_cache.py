"""The CasADi compile cache: per-user, private, verified before loading, and a VM fallback
when it cannot be used."""

from __future__ import annotations

import json
import os
import shutil
import stat

import casadi as ca
import numpy as np
import pytest

from controllers.mpc import qp

pytestmark = pytest.mark.skipif(
    shutil.which("gcc") is None and shutil.which("cc") is None, reason="needs a C compiler"
)


def _fun() -> ca.Function:
    x = ca.SX.sym("x", 2)
    return ca.Function("cache_probe", [x], [ca.sin(x) * 3.0])


def test_cache_is_private_and_reused(tmp_path, monkeypatch):
    monkeypatch.setenv("AUV_GYM_CACHE", str(tmp_path / "cache"))
    f = qp.compiled(_fun(), "probe")
    assert f.name() == "cache_probe" and f is not None
    np.testing.assert_allclose(np.asarray(f([0.5, 1.0])).ravel(), 3.0 * np.sin([0.5, 1.0]))
    folder = tmp_path / "cache"
    assert stat.S_IMODE(folder.stat().st_mode) & 0o077 == 0  # user only
    libs = list(folder.glob("probe_*.so"))
    assert len(libs) == 1 and libs[0].with_suffix(".sha256").is_file()
    mtime = libs[0].stat().st_mtime_ns
    qp.compiled(_fun(), "probe")
    assert libs[0].stat().st_mtime_ns == mtime  # verified and reused, not rebuilt


def test_tampered_library_is_not_loaded(tmp_path, monkeypatch):
    monkeypatch.setenv("AUV_GYM_CACHE", str(tmp_path / "cache"))
    qp.compiled(_fun(), "probe")
    lib = next((tmp_path / "cache").glob("probe_*.so"))
    lib.write_bytes(b"not the library that was built")
    f = qp.compiled(_fun(), "probe")  # hash mismatch: rebuilt, then loaded
    np.testing.assert_allclose(np.asarray(f([0.2, 0.0])).ravel(), 3.0 * np.sin([0.2, 0.0]))
    assert lib.read_bytes() != b"not the library that was built"


def test_unusable_cache_falls_back_to_the_virtual_machine(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("AUV_GYM_CACHE", str(blocker / "cache"))  # cannot be created
    fun = _fun()
    with pytest.warns(RuntimeWarning, match="virtual machine"):
        out = qp.compiled(fun, "probe")
    assert out is fun


def test_a_cache_others_could_write_is_refused_not_repaired(tmp_path, monkeypatch):
    """Before: a 0777 cache was chmod-ed to 0755 and a library planted in it beforehand
    (with its SHA-256 stamp beside it: whoever writes one writes both) was loaded."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("AUV_GYM_CACHE", str(folder))
    qp.compiled(_fun(), "probe")
    lib = next(folder.glob("probe_*.so"))
    folder.chmod(0o777)
    with pytest.warns(RuntimeWarning, match="not a private writable folder"):
        f = qp.compiled(_fun(), "probe")
    assert stat.S_IMODE(folder.stat().st_mode) == 0o777  # left as found, and not used
    np.testing.assert_allclose(np.asarray(f([0.3, 0.0])).ravel(), 3.0 * np.sin([0.3, 0.0]))
    folder.chmod(0o700)
    lib.chmod(0o666)  # a library others could have rewritten is not trusted either
    qp.compiled(_fun(), "probe")
    assert stat.S_IMODE(lib.stat().st_mode) & 0o022 == 0  # rebuilt, not loaded as found


def test_layout_slices_checks_the_blocks_that_travel_as_one():
    from auv_gym._build import layout_slices

    layout = (("A", 2), ("B", 1), ("C", 3), ("TAIL", 0))
    out = layout_slices(layout, contiguous=(("A", "B", "C"),))
    assert (out["A"], out["C"], out["TAIL"]) == (slice(0, 2), slice(3, 6), slice(6, None))
    with pytest.raises(ValueError, match="C must follow A"):
        layout_slices(layout, contiguous=(("A", "C"),))


def test_cache_folder_is_made_once_and_refused_in_a_cache_others_could_write(tmp_path, monkeypatch):
    """A cached folder (acados' shadow install, HPIPM relinked to another BLASFEO) is filled
    once and then reused as it is; in a cache others could write it is neither made nor
    handed out (whoever wrote there may have planted the libraries in it)."""
    from auv_gym._build import cache_folder

    folder = tmp_path / "cache"
    monkeypatch.setenv("AUV_GYM_CACHE", str(folder))
    calls = []

    def fill(tmp):
        calls.append(tmp)
        (tmp / "lib.so").write_text("made")

    made = cache_folder("probe", fill)
    assert made == folder / "probe" and (made / "lib.so").read_text() == "made"
    assert cache_folder("probe", fill) == made and len(calls) == 1
    assert not list(folder.glob("*.tmp"))  # the temporary folder became the folder
    folder.chmod(0o777)
    with pytest.raises(RuntimeError, match="not a private writable folder"):
        cache_folder("probe", fill)
    folder.chmod(0o700)


def test_a_cache_folder_is_private_under_any_umask_and_checked_before_reuse(tmp_path, monkeypatch):
    """The attack of issue #37: under ``umask 000`` the relinked-HPIPM folder was created
    0777, and any folder with a ``ready`` file was trusted, so a planted library ran. Now the
    folder and its files are user-only whatever the umask, and a folder whose files changed
    (or that others could write) is made again, not loaded."""
    from auv_gym._build import cache_folder

    monkeypatch.setenv("AUV_GYM_CACHE", str(tmp_path / "cache"))

    def fill(tmp):
        (tmp / "lib.so").write_text("ours")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "dep.so").write_text("ours too")

    old = os.umask(0)
    try:
        made = cache_folder("relinked", fill)
    finally:
        os.umask(old)
    for p in (made, made / "lib.so", made / "sub", made / "sub" / "dep.so"):
        assert not stat.S_IMODE(p.stat().st_mode) & 0o077, p
    # planted: a changed library, then a folder opened to others
    (made / "lib.so").chmod(0o600)
    (made / "lib.so").write_text("planted")
    again = cache_folder("relinked", fill)
    assert (again / "lib.so").read_text() == "ours"
    again.chmod(0o777)
    third = cache_folder("relinked", fill)
    assert not stat.S_IMODE(third.stat().st_mode) & 0o077
    # an old-style folder (an empty ready file, no manifest) is made again too
    (third / "ready").chmod(0o600)
    (third / "ready").write_text("")
    assert json.loads((cache_folder("relinked", fill) / "ready").read_text())["lib.so"]


def test_a_first_compile_says_so_at_a_terminal_only(tmp_path, monkeypatch):
    """Issue #39: the first-use compile was silent. At a terminal it says what it compiles
    and how long it took; captured or redirected stderr gets nothing."""
    import io

    from auv_gym import _build

    if _build.compiler() is None:
        pytest.skip("no C compiler")

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    monkeypatch.setenv("AUV_GYM_CACHE", str(tmp_path / "cache"))
    term = Terminal()
    monkeypatch.setattr(_build.sys, "stderr", term)
    assert _build.build_shared("int f(void) { return 1; }", "probe", fallback="x") is not None
    said = term.getvalue()
    assert said.startswith("auv-gym: compiling probe once") and said.rstrip().endswith(" s")
    again = Terminal()
    monkeypatch.setattr(_build.sys, "stderr", again)
    _build.build_shared("int f(void) { return 1; }", "probe", fallback="x")  # cached
    assert again.getvalue() == ""
    quiet = io.StringIO()  # not a terminal
    monkeypatch.setattr(_build.sys, "stderr", quiet)
    _build.build_shared("int g(void) { return 2; }", "probe2", fallback="x")
    assert quiet.getvalue() == ""
