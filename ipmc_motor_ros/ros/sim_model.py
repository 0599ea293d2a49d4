"""sim_node's model: load it, compile its kernels, name its actuators, judge a change.

A run-time parameter change is judged whole (:func:`judge_change`: a new model_config loads
the new model, which must keep the actuator count). The model's build and the kernels'
compile take about a minute without a compiled cache for this copy of the package:
:func:`compile_kernels` says so while it runs, not only after. A Ctrl-C during either ends
the process at once (``signals.interruptible``: numba's compiler must not be cut short by
an exception).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

import numpy as np

from ..model.errors import ModelError
from ..model.scales import load_torque_limit_nm
from ..model.state_fields import default_actuator_names
from ..settings.sim import SimSettings, load_torque_check
from ..settings.spec import ParamSpec
from . import fault_params as fp
from . import signals
from .params import StartupError, check_changes, model_refusal, settings_change, try_config

if TYPE_CHECKING:
    from ..model.motor import MotorSimulator

#: A start that has not loaded the compiled kernels after this long is compiling them.
COMPILE_NOTICE_S = 2.0


def build(name: str, config: Any, interruptible: bool = False,
          cleanup: Callable[[], Any] | None = None) -> Any:
    """Return the MotorSimulator of ``config`` (model_config ``name``), or why it cannot be.

    ``interruptible``: at start only (a Ctrl-C ends the process), never in a callback. The
    simulator's module (numba's start, about 1 s) is imported here, so that a start refused
    for its parameters or its file never pays for it.
    """
    try:
        with signals.interruptible(enabled=interruptible, cleanup=cleanup,
                                   what='the model\'s build'):
            from ..model.motor import MotorSimulator
            return MotorSimulator(config)
    except (ModelError, OSError, ValueError) as exc:
        return model_refusal(name, exc)


def compile_kernels(sim: MotorSimulator, log: Any, cleanup: Callable[[], Any]) -> None:
    """Run one step of ``sim`` (compiling its kernels if need be) and reset it.

    Warns after COMPILE_NOTICE_S that it is compiling, and how long it took.
    """
    t0 = time.monotonic()
    notice = threading.Timer(COMPILE_NOTICE_S, lambda: log.warn(
        'compiling the motor kernels (no compiled cache for this copy of the package; '
        'about a minute, once: python -m ipmc_motor_ros.model.warmup after installing '
        'does it ahead) ...'))
    notice.daemon = True
    notice.start()
    try:
        with signals.interruptible(cleanup=cleanup, what='the kernels\' compile'):
            sim.advance(sim.config.time_step_s, 1, np.zeros(sim.n_actuators))
    finally:
        notice.cancel()
    sim.reset()
    took = time.monotonic() - t0
    if took > COMPILE_NOTICE_S:
        log.warn(f'compiling the motor kernels took {took:.0f} s')


def model_check(settings: SimSettings, config: Any) -> str:
    """Return why sim_node settings do not fit the motor model ``config``, or ''."""
    return load_torque_check(settings.load_torque_nm, config)


def resolve_names(names: Sequence[str], shipped: Sequence[str], config: Any,
                  log: Any = None) -> list[str]:
    """Return the actuator names: ``names``, or the shipped pattern for ``config``'s count.

    StartupError when a user's ``actuator_names`` (not the ``shipped`` ones) does not have
    one entry per actuator.
    """
    n = config.n_actuators
    names = list(names)
    if len(names) != n:
        if names != list(shipped):
            raise StartupError(f'parameters refused: actuator_names has {len(names)} '
                               f'entries, the model {config.name!r} {n} actuators')
        names = default_actuator_names(n)                # the shipped names' pattern
        if log is not None:
            log.info(f'actuators named {", ".join(names)}')
    return names


def load_torque_range(config: Any) -> tuple[float, str]:
    """Return load_torque's bound for ``config`` (+- its blocking torque) and its words."""
    limit = load_torque_limit_nm(config)
    return limit, f' (+-{limit:.3g} N m: the blocking torque of {config.name!r})'


@dataclass(frozen=True)
class Change:
    """A run-time parameter change judged: what it makes, or why it is refused."""

    settings: SimSettings | None                 # (None: refused)
    faults: dict[str, Any] = field(default_factory=dict)    # per-actuator, by parameter
    sim: Any = None                              # a new model to install, or None
    reason: str = ''


def judge_change(settings: SimSettings, faults: Mapping[str, Any],
                 specs: Mapping[str, ParamSpec], params: Sequence[Any], sim: Any) -> Change:
    """Judge rclpy ``params`` against sim_node's ``settings``, ``faults`` and model ``sim``.

    A new ``model_config`` is loaded here (its actuator count must stay); the settings
    must then fit the model they will run (:func:`model_check`).
    """
    new, reason = settings_change(settings, params)
    if new is None:
        return Change(None, dict(faults), reason=reason)
    merged, reason = check_changes(specs, faults, [p for p in params if p.name in faults],
                                   fp.fault_check)
    if reason:
        return Change(None, dict(faults), reason=reason)
    faults = {k: merged[k] for k in faults}
    loaded = None
    if new.model_config != settings.model_config:
        config = try_config(new.model_config)
        if isinstance(config, str):
            return Change(None, faults, reason=config)
        if config.n_actuators != sim.n_actuators:
            return Change(None, faults, reason=(
                f'model_config {new.model_config!r} has {config.n_actuators} actuators, '
                f'the node {sim.n_actuators} (actuator_names is read-only)'))
        loaded = build(new.model_config, config)
        if isinstance(loaded, str):
            return Change(None, faults, reason=loaded)
    reason = model_check(new, (loaded or sim).config)
    return Change(None if reason else new, faults, loaded, reason)
