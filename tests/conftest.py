"""Test configuration: headless rendering unless the caller chose a GL backend."""

import os

# MuJoCo picks its OpenGL backend when first imported: set it before any test imports it.
os.environ.setdefault("MUJOCO_GL", "egl")
