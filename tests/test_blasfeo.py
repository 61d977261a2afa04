"""The BLASFEO build under the RTI's HPIPM (``MPCConfig.blasfeo``, controllers/blasfeo.py):
the choice is checked; HPIPM relinked to a renamed copy of casadi's own BLASFEO -- the same
machine code by another path -- is the solver in use and gives the default's QP steps bit for
bit; builds it cannot run on are refused with the reason; and, where acados is installed,
HPIPM on acados' AVX2 BLASFEO solves the same QPs to rounding."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import casadi
import numpy as np
import pytest

from auv_gym._build import compiler, patchelf
from auv_gym.params import TABLE_I
from auv_gym.thrusters import wrench_limits
from controllers import blasfeo
from controllers.hpipm_qp import available as hpipm_available
from controllers.mpc import NMPC, MPCConfig
from tests.test_mpc import _qp_step, _random_rti_qps

CASADI = Path(casadi.__file__).resolve().parent
needs_relink = pytest.mark.skipif(
    not hpipm_available() or patchelf() is None,
    reason="relinking HPIPM needs a C compiler and patchelf (the test extra installs it)",
)


def test_blasfeo_choice_is_checked():
    """Only the direct solver runs on another BLASFEO: a name that is neither a build nor a
    file, or the choice with CasADi's interface, OSQP or no code generation, is an error
    naming the setting."""
    with pytest.raises(ValueError, match=r"MPCConfig\.blasfeo"):
        MPCConfig(blasfeo="openblas")
    for other in ({"qp_solver": "osqp"}, {"qp_solver": "hpipm_casadi"}, {"codegen": False}):
        with pytest.raises(ValueError, match="needs the direct solver"):
            MPCConfig(blasfeo="acados", **other)
    assert MPCConfig(blasfeo=CASADI / "libblasfeo.so").blasfeo == str(CASADI / "libblasfeo.so")


def test_acados_blasfeo_without_acados_says_how_to_enable_it(monkeypatch):
    from controllers import acados_libs

    monkeypatch.setattr(acados_libs, "_acados_package", lambda: None)
    with pytest.raises(RuntimeError, match="make acados"):
        blasfeo.hpipm_libraries("acados")


@needs_relink
def test_hpipm_relinked_to_a_copy_of_casadis_blasfeo_is_the_default_bit_for_bit(tmp_path):
    """casadi's BLASFEO given as a path: HPIPM and BLASFEO are loaded a second time under
    SONAMEs of their own (both copies are mapped into the process beside casadi's), and the
    QP steps equal the default's to the bit -- the same kernels -- with the same iterations."""
    own = tmp_path / "blasfeo" / "lib"
    own.mkdir(parents=True)
    shutil.copy2(CASADI / "libblasfeo.so", own / "libblasfeo.so")
    shutil.copytree(CASADI / "include", tmp_path / "blasfeo" / "include")
    limits = wrench_limits(TABLE_I)
    relinked = NMPC(TABLE_I, 0.05, *limits, MPCConfig(blasfeo=str(own / "libblasfeo.so")))
    assert relinked.hpipm is not None
    assert relinked.hpipm.blasfeo_features == "generic"
    hpipm, lib = blasfeo.hpipm_libraries(own / "libblasfeo.so")
    mapped = Path("/proc/self/maps").read_text()
    assert str(hpipm) in mapped and str(lib) in mapped and str(CASADI / "libhpipm.so") in mapped
    for x0, refs, deltas in _random_rti_qps(3, seed=7, spread=1.0):
        config = MPCConfig(blasfeo=str(own / "libblasfeo.so"))
        step, status, iters = _qp_step(config, x0, refs, deltas)
        default, status_d, iters_d = _qp_step(MPCConfig(), x0, refs, deltas)
        assert status == status_d == "ok" and iters == iters_d
        np.testing.assert_array_equal(step, default)


@needs_relink
def test_builds_it_cannot_run_on_are_refused_with_the_reason(tmp_path):
    """No headers to check; headers whose structs differ from casadi's; a library that is
    not BLASFEO: each a RuntimeError saying which."""
    alone = tmp_path / "alone"
    alone.mkdir()
    shutil.copy2(CASADI / "libblasfeo.so", alone / "libblasfeo.so")
    with pytest.raises(RuntimeError, match=r"no blasfeo_common\.h found"):
        blasfeo.hpipm_libraries(alone / "libblasfeo.so")

    other = tmp_path / "other"
    (other / "include").mkdir(parents=True)
    shutil.copy2(CASADI / "libblasfeo.so", other / "libblasfeo.so")
    header = (CASADI / "include" / "blasfeo_common.h").read_text()
    assert "int memsize;" in header
    (other / "include" / "blasfeo_common.h").write_text(
        header.replace("int memsize;", "long memsize;", 1)
    )
    with pytest.raises(RuntimeError, match=r"differ in blasfeo_common\.h"):
        blasfeo.hpipm_libraries(other / "libblasfeo.so")

    stranger = tmp_path / "stranger"
    shutil.copytree(other / "include", stranger / "include")
    (stranger / "include" / "blasfeo_common.h").write_text(header)
    source = tmp_path / "f.c"
    source.write_text("int f(void) { return 0; }\n")
    cc = compiler()
    assert cc is not None  # needs_relink
    subprocess.run(
        [cc, "-shared", "-fPIC", str(source), "-o", str(stranger / "libf.so")], check=True
    )
    with pytest.raises(RuntimeError, match="is not a BLASFEO library"):
        blasfeo.hpipm_libraries(stranger / "libf.so")


def test_direct_hpipm_on_acados_blasfeo_solves_the_same_qp():
    """Where acados is installed: HPIPM on acados' BLASFEO (AVX2/FMA kernels) and on casadi's
    (generic C), both loaded in one process and each bound to its own build (as the
    libraries report it), take the same iterations to the same step as OSQP's; the two
    HPIPM steps differ by rounding only."""
    from controllers import acados_libs

    if not hpipm_available() or acados_libs.install() is None:
        pytest.skip(acados_libs.ENABLE_HINT)
    limits = wrench_limits(TABLE_I)
    fast = NMPC(TABLE_I, 0.05, *limits, MPCConfig(blasfeo="acados"))
    generic = NMPC(TABLE_I, 0.05, *limits, MPCConfig())
    assert fast.hpipm is not None and generic.hpipm is not None
    assert "AVX2" in fast.hpipm.blasfeo_features
    assert generic.hpipm.blasfeo_features == "generic"
    assert fast.qp_backend.endswith("BLASFEO acados)")
    for x0, refs, deltas in _random_rti_qps(3, seed=7, spread=1.0):
        steps = [_qp_step(c, x0, refs, deltas) for c in (MPCConfig(blasfeo="acados"), MPCConfig())]
        reference, _, _ = _qp_step(MPCConfig(qp_solver="osqp"), x0, refs, deltas)
        (on_acados, status_a, iters_a), (on_casadi, status_c, iters_c) = steps
        assert status_a == status_c == "ok" and iters_a == iters_c
        scale = max(1.0, np.abs(reference).max())
        np.testing.assert_allclose(on_acados, reference, atol=1e-6 * scale)
        np.testing.assert_allclose(on_acados, on_casadi, atol=1e-10 * scale)
