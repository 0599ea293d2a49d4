"""sim_node's model: loading it, compiling its kernels with a notice, naming its actuators.

The model's build and the kernels' compile take about a minute without a compiled cache
for this copy of the package: :func:`compile_kernels` says so while it runs, not only
after. A Ctrl-C during either ends the process at once (``signals.interruptible``:
numba's compiler must not be cut short by an exception).
"""

from __future__ import annotations

import threading
import time
from typing import Any, Callable, Sequence

import numpy as np

from ..model.errors import ModelError
from ..model.motor import MotorSimulator, load_motor_config
from ..model.state_fields import default_actuator_names
from ..settings.sim import SimSettings, load_torque_check
from . import signals
from .params import StartupError

#: A start that has not loaded the compiled kernels after this long is compiling them.
COMPILE_NOTICE_S = 2.0


def try_load(name: str, interruptible: bool = False,
             cleanup: Callable[[], Any] | None = None) -> Any:
    """Return ``(MotorSimulator, MotorConfig)`` of model ``name``, or why it cannot be built.

    ``interruptible``: at start only (a Ctrl-C ends the process), never in a callback.
    """
    try:
        with signals.interruptible(enabled=interruptible, cleanup=cleanup,
                                   what='the model\'s build'):
            sim = MotorSimulator(load_motor_config(name))
        return sim, sim.config
    except (ModelError, OSError, ValueError) as exc:
        return f'model_config {name!r}: {exc}'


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


def resolve_names(names: Sequence[str], shipped: Sequence[str], sim: Any,
                  log: Any = None) -> list[str]:
    """Return the actuator names: ``names``, or the shipped pattern for ``sim``'s count.

    StartupError when a user's ``actuator_names`` (not the ``shipped`` ones) does not have
    one entry per actuator.
    """
    n = sim.n_actuators
    names = list(names)
    if len(names) != n:
        if names != list(shipped):
            raise StartupError(f'parameters refused: actuator_names has {len(names)} '
                               f'entries, the model {sim.config.name!r} {n} actuators')
        names = default_actuator_names(n)                # the shipped names' pattern
        if log is not None:
            log.info(f'actuators named {", ".join(names)}')
    return names
