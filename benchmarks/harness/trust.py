"""The opt-ins of the trust boundary: what may run code that a file names.

A results folder, the scenario copied into it, a policy pickle, a build cache and a
third-party controller are untrusted input (``docs/benchmarks.md``, *Trust model*). Reading
them never imports code unless the user opts in:

- ``AUV_GYM_TRUST_PLUGINS=1`` (or ``auv-bench --trust-plugins``): import the code that a
  scenario's ``[method.<name>] entry_point`` names (:func:`plugins_trusted`);
- ``AUV_GYM_TRUST_POLICIES=1`` (or ``trust=True``): unpickle an RL policy's normaliser
  (:mod:`controllers.rl`).
"""

from __future__ import annotations

import os

__all__ = ["TRUST_PLUGINS_ENV", "plugins_trusted"]

#: The opt-in to import the code a scenario's ``entry_point`` names.
TRUST_PLUGINS_ENV = "AUV_GYM_TRUST_PLUGINS"


def plugins_trusted() -> bool:
    """Whether this process may import the code that a scenario's ``entry_point`` names:
    only with ``AUV_GYM_TRUST_PLUGINS=1`` (a scenario copied with a results folder is data,
    and an entry point is code)."""
    return os.environ.get(TRUST_PLUGINS_ENV) == "1"
