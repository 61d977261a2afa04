"""The method registry: one entry per method, its metadata and how to build it.

Light on purpose (no CasADi, no torch): the CLI, tables and figures read names, labels,
colours and descriptions from here; a controller is only imported when :meth:`MethodSpec.build`
is called. As in Gymnasium's env registry, the builder is an entry point ``"module:function"``
resolved on first use; it is called as ``function(name, **kwargs)``.

The methods themselves (what each one computes, the paper's reference, our settings) are
documented where they are built, :mod:`controllers.methods`.

Methods from outside the project join the same registry: :func:`register_method` at run
time, ``entry_point = "pkg.module:build"`` in a scenario's ``[method.<name>]`` table, or an
installed package's entry point in the group ``auv_gym.methods`` (discovered on first use
of :data:`METHODS`). ``examples/custom_controller`` is one, end to end.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import inspect
import re
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from controllers.base import Controller

__all__ = [
    "AXES",
    "DFGP_LAMBDAS",
    "ENTRY_POINT_GROUP",
    "METHODS",
    "MethodSpec",
    "make_method",
    "register_method",
    "unregister_method",
]

#: The entry-point group under which installed packages declare methods.
ENTRY_POINT_GROUP = "auv_gym.methods"
_METHOD_NAME = re.compile(r"[a-z0-9][a-z0-9._-]*")

#: The axes of the 4-DOF disturbance ``Delta = [X, Y, Z, Mz]`` (body surge, sway and heave
#: force in N, yaw moment in N m), in that order everywhere (columns ``delta_<axis>``).
AXES: tuple[str, ...] = ("x", "y", "z", "mz")

#: The forgetting factors of the fixed-lambda GPs and of DF-GP (the paper's K = 3).
DFGP_LAMBDAS: tuple[float, ...] = (1.0, 0.8, 0.6)


@dataclass(frozen=True)
class MethodSpec:
    """A registered method.

    Attributes:
        name: registry name (CLI, scenario files, tables, folders).
        label: how figures name it.
        colour: its colour in every figure (matplotlib colour string).
        description: one line for ``auv-bench list`` and the docs.
        entry_point: ``"module:function"`` building the controller as
            ``function(name, **kwargs)``, or that function itself (a method registered at
            run time).
        kwargs: keyword arguments of the builder.
        group: ``"baseline"``, ``"learner"``, ``"dfgp"`` (DF-GP and the fixed factors it
            combines: Fig. 4), ``"rl"``, or ``"plugin"`` (registered from outside).
        disturbance_free: run the scenario without its disturbance (the ``ideal`` row).
        default_run: whether a scenario that names no methods runs it (the built-in ``pd``
            does not: it is ``auv-bench demo``'s yardstick, not one of Table II's rows).
        unavailable: returns why the method cannot run here (e.g. no trained policy), or
            None when it can.
    """

    name: str
    label: str
    colour: str
    description: str
    entry_point: str | Callable[..., Controller]
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    group: str = "learner"
    disturbance_free: bool = False
    default_run: bool = True
    unavailable: Callable[[], str | None] = lambda: None

    def _builder(self) -> Callable[..., Controller]:
        if callable(self.entry_point):
            return self.entry_point
        module, _, function = self.entry_point.partition(":")
        return getattr(importlib.import_module(module), function)

    def build(self, **options: Any) -> Controller:
        """A fresh controller of this method; ``options`` (a scenario's ``[method.<name>]``
        table) are keyword arguments of its builder beyond the registry's ``kwargs``."""
        return self._builder()(self.name, **{**self.kwargs, **self.check_options(options)})

    def option_names(self) -> list[str]:
        """The options its builder takes beyond the registry's ``kwargs``."""
        parameters = inspect.signature(self._builder()).parameters
        return [n for n in parameters if n != "name" and n not in self.kwargs]

    def check_options(self, options: Mapping[str, Any]) -> dict[str, Any]:
        """``options`` if the builder accepts them, else a ValueError naming the bad one and
        the options it takes (checked against its signature: nothing is built)."""
        allowed = self.option_names()
        for key in options:
            if key not in allowed:
                raise ValueError(
                    f"method {self.name!r} has no option {key!r}; its options: "
                    + (", ".join(allowed) or "none")
                )
        return dict(options)


def _rl_unavailable(policy: str, algo: str) -> str | None:
    from importlib.util import find_spec

    from controllers.rl import policy_dir

    if find_spec("stable_baselines3") is None:
        return f"rl-{policy} needs the rl extra (pip install '.[rl]')"
    if not (policy_dir(policy) / "policy.zip").is_file():
        return (
            f"rl-{policy}: no policy at {policy_dir(policy) / 'policy.zip'}; train one with: "
            f"auv-bench train-rl --algo {algo} --out DIR/{policy} (then AUV_GYM_RL_DIR=DIR "
            "AUV_GYM_TRUST_POLICIES=1: loading unpickles)"
        )
    return None


#: The shipped RL policies (folder under controllers/policies) -- name, algorithm, colour, what
#: it observes (results/rl/README.md has how each was trained).
RL_POLICIES = (
    ("sac", "sac", "#6b6ecf", "SAC, observation extras; open water and pool, median of 3 seeds"),
    ("ppo", "ppo", "#b5cf6b", "PPO, last 4 observations; open water and pool, median of 3 seeds"),
    ("ppo-extras", "ppo", "#8ca252", "PPO, observation extras; open water only (one seed)"),
)


#: Residual policies over a base method (controllers.residual) -- name, algorithm, base,
#: label, colour, what it is. Each ships as the median of 3 training seeds
#: (results/rl/validation-residual*.md). A scenario runs them only when it names them
#: (default_run=False: the shipped scenarios' rows stay as committed).
RESIDUAL_POLICIES = (
    ("residual-ppo", "ppo", "no-gp", "RL residual (PPO)", "#637939", "PPO residual on no-gp"),
    ("residual-sac", "sac", "no-gp", "RL residual (SAC)", "#7b4173", "SAC residual on no-gp"),
    (
        "residual-dfgp-ppo",
        "ppo",
        "df-gp",
        "RL residual on DF-GP (PPO)",
        "#bd9e39",
        "PPO residual on df-gp",
    ),
)

_M = "controllers.methods:"
_LAMBDA_COLOURS = {1.0: "#9467bd", 0.8: "#e377c2", 0.6: "#8c6d31"}

#: The built-in methods, in the order of the tables and figures.
_BUILTIN: dict[str, MethodSpec] = {
    spec.name: spec
    for spec in (
        MethodSpec(
            "ideal",
            "Ideal",
            "#7f7f7f",
            "nominal MPC on the undisturbed scenario",
            _M + "nominal",
            group="baseline",
            disturbance_free=True,
        ),
        MethodSpec(
            "no-gp",
            "No GP",
            "#d62728",
            "nominal MPC, Delta = 0, disturbance present",
            _M + "nominal",
            group="baseline",
        ),
        MethodSpec(
            "oracle",
            "Oracle",
            "#17becf",
            "MPC given the true current Delta (lower bound)",
            _M + "oracle",
            group="baseline",
        ),
        MethodSpec(
            "last-delta",
            "Last Δ",
            "#bcbd22",
            "last measured Delta held (naive baseline)",
            _M + "hold_last",
            group="baseline",
        ),
        MethodSpec(
            "mhe-mpc", "MHE-MPC", "#8c564b", "moving-horizon estimate of Delta [30]", _M + "mhe"
        ),
        MethodSpec("gp-mpc", "GP-MPC", "#ff7f0e", "dense GP on D1 + D2 [14]", _M + "gp_mpc"),
        MethodSpec(
            "fast-agp",
            "Fast-AGP",
            "#2ca02c",
            "forgetting sparse GP, lambda 0.97, dynamic inducing [19]",
            _M + "fast_agp",
        ),
        *(
            MethodSpec(
                f"lambda-{lam:.1f}",
                f"λ = {lam:.1f}",
                _LAMBDA_COLOURS[lam],
                f"ASGP, fixed forgetting factor {lam}",
                _M + "fixed_lambda",
                {"lam": lam},
                group="dfgp",
            )
            for lam in DFGP_LAMBDAS
        ),
        MethodSpec(
            "df-gp",
            "DF-GP",
            "#1f77b4",
            "DF-GP: LP weights (26) over lambdas 1, 0.8, 0.6",
            _M + "df_gp",
            {"weights": "lp"},
            group="dfgp",
        ),
        MethodSpec(
            "df-gp-qp",
            "DF-GP (QP)",
            "#393b79",
            "DF-GP with convex (QP) weights (not in the paper)",
            _M + "df_gp",
            {"weights": "qp"},
            group="dfgp",
        ),
        MethodSpec(
            "pd",
            "PD",
            "#aec7e8",
            "body-frame PD + model feed-forward, no MPC (demo's yardstick)",
            _M + "pd",
            group="baseline",
            default_run=False,
        ),
        *(
            MethodSpec(
                f"rl-{policy}",
                f"RL ({policy.upper()})",
                colour,
                f"stable-baselines3 policy (model-free): {description}",
                "controllers.rl:build",
                {"algo": algo, "policy": policy},
                group="rl",
                unavailable=functools.partial(_rl_unavailable, policy, algo),
            )
            for policy, algo, colour, description in RL_POLICIES
        ),
        *(
            MethodSpec(
                f"rl-{policy}",
                label,
                colour,
                f"stable-baselines3 residual policy: {description}, 25 % authority",
                "controllers.residual:build",
                {"algo": algo, "policy": policy, "base": base},
                group="rl",
                default_run=False,
                unavailable=functools.partial(_rl_unavailable, policy, algo),
            )
            for policy, algo, base, label, colour, description in RESIDUAL_POLICIES
        ),
    )
}


class _MethodRegistry(Mapping[str, MethodSpec]):
    """The method registry: the built-in methods, those registered at run time
    (:func:`register_method`, a scenario's ``entry_point``) and those that installed packages
    declare under the entry-point group :data:`ENTRY_POINT_GROUP` -- discovered on first
    use, so that importing this module stays light and a broken plugin cannot stop it."""

    def __init__(self, builtin: Mapping[str, MethodSpec]) -> None:
        self._specs: dict[str, MethodSpec] = dict(builtin)
        self._builtin = frozenset(builtin)
        self._discovered = False

    def _discover(self) -> None:
        if not self._discovered:
            self.discover()

    @property
    def builtin(self) -> tuple[str, ...]:
        """The built-in methods' names, in the registry's order."""
        return tuple(name for name in self._specs if name in self._builtin)

    @property
    def defaults(self) -> tuple[str, ...]:
        """What a scenario without ``[run] methods`` runs -- the built-in methods with
        ``default_run``, in the registry's order (installing a plugin changes no shipped
        scenario's runs)."""
        return tuple(n for n in self.builtin if self._specs[n].default_run)

    def discover(self) -> list[str]:
        """Register the methods of the installed packages' entry points (group
        :data:`ENTRY_POINT_GROUP`) not registered yet; returns their names. Runs by itself
        on first use; call it again after installing a plugin into a running process. A
        plugin that fails to load, or whose name is taken, is skipped with a warning (the
        one rule of every registry, :func:`auv_gym.plugins.discover`)."""
        from auv_gym.plugins import discover

        self._discovered = True
        return discover(
            ENTRY_POINT_GROUP,
            self._specs,
            lambda ep: self._specs[ep.name].entry_point == ep.value,
            lambda ep: self._add(_spec_from_entry_point(ep), override=False),
        )

    def _add(self, spec: MethodSpec, override: bool) -> None:
        if not isinstance(spec.name, str) or not _METHOD_NAME.fullmatch(spec.name):
            raise ValueError(
                f"method name {spec.name!r}: use lower-case letters, digits, '.', '_' and "
                "'-' (it names folders and table rows)"
            )
        if spec.name in self._builtin:
            raise ValueError(f"method {spec.name!r} is built in and cannot be replaced")
        if spec.name in self._specs and not override:
            before = self._specs[spec.name].entry_point
            raise ValueError(
                f"method {spec.name!r} is registered already ({before}); pass override=True "
                "to replace it"
            )
        self._specs[spec.name] = spec

    def _remove(self, name: str) -> None:
        if name in self._builtin:
            raise ValueError(f"method {name!r} is built in and cannot be removed")
        self._specs.pop(name, None)

    def __getitem__(self, name: str) -> MethodSpec:
        if name not in self._specs:
            self._discover()
        return self._specs[name]

    def __iter__(self) -> Iterator[str]:
        self._discover()
        return iter(list(self._specs))

    def __len__(self) -> int:
        self._discover()
        return len(self._specs)

    def __contains__(self, name: object) -> bool:
        if name not in self._specs:
            self._discover()
        return name in self._specs

    def __repr__(self) -> str:
        return f"MethodRegistry({', '.join(self)})"


def _spec_from_entry_point(ep: Any) -> MethodSpec:
    """A plugin's entry point: a :class:`MethodSpec` (registered as it is, under its own
    name, which must be the entry point's) or a builder ``function(name, **kwargs)``
    (registered under the entry point's name, described by its docstring's first line; the
    function's own ``label`` and ``colour`` attributes, if it sets them -- ``build.label =
    "PID"`` -- name it in tables and figures)."""
    target = ep.load()
    if isinstance(target, MethodSpec):
        if target.name != ep.name:
            raise ValueError(
                f"the MethodSpec is named {target.name!r}, the entry point {ep.name!r}"
            )
        return target
    if not callable(target):
        raise TypeError(f"{ep.value} is neither a MethodSpec nor a builder function")
    doc = (inspect.getdoc(target) or "").strip().splitlines()
    dist = getattr(getattr(ep, "dist", None), "name", None)
    label, colour = getattr(target, "label", None), getattr(target, "colour", None)
    return _make_spec(
        ep.name,
        ep.value,  # by its "module:function" (not the loaded object): it reaches workers
        label=label if isinstance(label, str) else None,
        colour=colour if isinstance(colour, str) else None,
        description=doc[0] if doc else f"plugin method ({dist or ep.value})",
    )


#: Colours for methods that name none (matplotlib's tab20 without the built-ins' tab10).
_PLUGIN_COLOURS = (
    "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5",
    "#c49c94", "#f7b6d2", "#c7c7c7", "#dbdb8d", "#9edae5",
)  # fmt: skip


def _make_spec(
    name: str,
    entry_point: str | Callable[..., Controller],
    *,
    label: str | None = None,
    colour: str | None = None,
    description: str = "",
    kwargs: Mapping[str, Any] | None = None,
    group: str = "plugin",
    disturbance_free: bool = False,
    unavailable: Callable[[], str | None] | None = None,
) -> MethodSpec:
    if isinstance(entry_point, str):
        module, sep, function = entry_point.partition(":")
        if not (module and sep and function):
            raise ValueError(f"entry_point {entry_point!r}: expected 'package.module:function'")
    elif not callable(entry_point):
        raise TypeError(f"entry_point must be 'module:function' or callable, got {entry_point!r}")
    if colour is None:
        digest = int(hashlib.sha256(name.encode()).hexdigest(), 16)
        colour = _PLUGIN_COLOURS[digest % len(_PLUGIN_COLOURS)]
    return MethodSpec(
        name,
        label or name,
        colour,
        description or f"registered method ({name})",
        entry_point,
        dict(kwargs or {}),
        group=group,
        disturbance_free=disturbance_free,
        unavailable=unavailable or (lambda: None),
    )


def register_method(
    name: str,
    entry_point: str | Callable[..., Controller],
    *,
    label: str | None = None,
    colour: str | None = None,
    description: str = "",
    kwargs: Mapping[str, Any] | None = None,
    group: str = "plugin",
    disturbance_free: bool = False,
    unavailable: Callable[[], str | None] | None = None,
    override: bool = False,
) -> MethodSpec:
    """Register a method, so that scenarios, ``auv-bench``, tables and figures know it.

    Args:
        name: registry name (lower-case letters, digits, ``.``, ``_``, ``-``): scenario
            files, ``--methods``, folders and table rows use it.
        entry_point: the builder, ``"package.module:function"`` (resolved on first build,
            in every process: the form that reaches sweep workers and Ray nodes) or the
            function itself (this process and its forked workers only). It is called as
            ``function(name, **kwargs, **options)`` and returns a fresh
            :class:`~controllers.base.Controller`.
        label: how tables and figures name it (default ``name``).
        colour: its matplotlib colour (default: one of tab20's light shades, by name).
        description: one line for ``auv-bench list``.
        kwargs: fixed keyword arguments of the builder.
        group: a free label (built-ins use ``baseline``, ``learner``, ``dfgp``, ``rl``).
        disturbance_free: run scenarios without their disturbance (as ``ideal``).
        unavailable: returns why the method cannot run here, or None.
        override: replace a method registered under ``name`` before (not a built-in one).

    Returns:
        The registered :class:`MethodSpec`.

    Raises:
        ValueError: an invalid or taken name (without ``override``), a built-in name, or an
            entry point that is not ``module:function``.

    Installed packages register methods without being imported by the user: declare the
    builder under the entry-point group ``auv_gym.methods`` (``pyproject.toml``:
    ``[project.entry-points."auv_gym.methods"] my-mpc = "my_pkg.methods:build"``).
    """
    spec = _make_spec(
        name,
        entry_point,
        label=label,
        colour=colour,
        description=description,
        kwargs=kwargs,
        group=group,
        disturbance_free=disturbance_free,
        unavailable=unavailable,
    )
    METHODS._add(spec, override=override)
    return spec


def unregister_method(name: str) -> None:
    """Remove a method registered with :func:`register_method` (no-op if absent)."""
    METHODS._remove(name)


#: Every method -- the built-ins in the order of the tables and figures, then those registered
#: (:func:`register_method`, scenarios' ``entry_point``, installed packages' entry points).
METHODS = _MethodRegistry(_BUILTIN)


def make_method(name: str, **options: Any) -> Controller:
    """A fresh controller for the registered method ``name`` (``options``: keyword arguments
    of its builder, e.g. ``lambdas`` of df-gp; see :meth:`MethodSpec.check_options`).

    Raises:
        ValueError: unknown name (the message lists the valid ones).
        FileNotFoundError: the method cannot run here (e.g. no trained policy; says why).
    """
    try:
        spec = METHODS[name]
    except KeyError:
        raise ValueError(f"unknown method {name!r}; valid: {', '.join(METHODS)}") from None
    reason = spec.unavailable()
    if reason:
        raise FileNotFoundError(reason)
    return spec.build(**options)
