"""Typed settings of the motor's drive and of every node: the one schema; ROS-free.

One frozen dataclass per node (:mod:`.sim`, :mod:`.driver`, :mod:`.recorder`,
:mod:`.replay`) over :mod:`.schema`; a field is one parameter (name, unit, range, default
source, doc). The ROS parameters, the CLI flags and the live view's controls are made
from these fields. See docs/architecture.md.

The names below are loaded when first used (PEP 562): the recorder and the replay import
their own settings without the drive's and the sim's, which load the compiled motor model
(numba, about 1.4 s of a process start).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .driver import DriverSettings
    from .recorder import RecorderSettings
    from .replay import ReplaySettings
    from .schema import Settings, SettingsError, setting
    from .sim import SimSettings

#: Where each name lives.
_MODULES = {'DriverSettings': '.driver', 'RecorderSettings': '.recorder',
            'ReplaySettings': '.replay', 'Settings': '.schema', 'SettingsError': '.schema',
            'setting': '.schema', 'SimSettings': '.sim'}

__all__ = ['DriverSettings', 'RecorderSettings', 'ReplaySettings', 'Settings',
           'SettingsError', 'SimSettings', 'setting']


def __getattr__(name: str) -> Any:
    """Load ``name`` from its module on first use."""
    where = _MODULES.get(name)
    if where is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    return getattr(importlib.import_module(where, __name__), name)
