"""controllers: the learning-based MPC family of the paper and its baselines.

* :func:`make_method` / :func:`register_method` -- the method registry (:data:`METHODS`):
  ``no-gp``, ``gp-mpc``, ``fast-agp``, ``lambda-*``, ``df-gp``, ``mhe-mpc``, ``pd``, the RL
  families and any plugin's;
* :class:`Controller`, :class:`ControlContext`, :class:`StepStats` -- the interface a
  controller implements and what the harness gives it;
* :class:`MPCController` with :class:`NMPC` / :class:`MPCConfig` -- the RTI MPC of eq. (12)
  and the disturbance estimators it takes (:class:`DisturbanceEstimator`,
  :class:`GPEstimator`, :class:`DFGPEstimator`, :class:`NoDisturbance`, :class:`Oracle`);
* :class:`Measurement` -- one step's measurement, the disturbance of eq. (9) with it.

``import controllers`` imports none of them (nor CasADi): a name is imported from its module
when first used (PEP 562), as in :mod:`auv_gym`.
"""

from __future__ import annotations

from auv_gym._lazy import lazy_names

__all__ = [
    "METHODS",
    "NMPC",
    "ControlContext",
    "Controller",
    "DFGPEstimator",
    "DisturbanceEstimator",
    "GPEstimator",
    "MPCConfig",
    "MPCController",
    "Measurement",
    "MethodSpec",
    "NoDisturbance",
    "Oracle",
    "PDController",
    "StepStats",
    "make_method",
    "register_method",
    "unregister_method",
]

#: Where each public name lives.
_LAZY = {
    "ControlContext": "controllers.base",
    "Controller": "controllers.base",
    "StepStats": "controllers.base",
    "DFGPEstimator": "controllers.estimators",
    "DisturbanceEstimator": "controllers.estimators",
    "GPEstimator": "controllers.estimators",
    "NoDisturbance": "controllers.estimators",
    "Oracle": "controllers.estimators",
    "Measurement": "controllers.measurement",
    "MPCController": "controllers.methods",
    "MPCConfig": "controllers.mpc",
    "NMPC": "controllers.mpc",
    "PDController": "controllers.pd",
    "METHODS": "controllers.registry",
    "MethodSpec": "controllers.registry",
    "make_method": "controllers.registry",
    "register_method": "controllers.registry",
    "unregister_method": "controllers.registry",
}


__getattr__, __dir__ = lazy_names(__name__, _LAZY)
