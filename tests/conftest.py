"""Test configuration: headless rendering unless the caller chose a GL backend."""

import os

import pytest

# MuJoCo picks its OpenGL backend when first imported: set it before any test imports it.
os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture
def opengl() -> None:
    """Skip the test, saying why, where MuJoCo has no OpenGL backend (no EGL / OSMesa)."""
    import mujoco

    try:
        ctx = mujoco.GLContext(64, 64)
        ctx.make_current()
        ctx.free()
    except Exception as exc:
        pytest.skip(f"no OpenGL backend for MuJoCo ({os.environ.get('MUJOCO_GL')}): {exc}")
