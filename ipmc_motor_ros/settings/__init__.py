"""Typed settings of the motor's drive and of every node: the one schema; ROS-free.

One frozen dataclass per node (:mod:`.sim`, :mod:`.driver`, :mod:`.recorder`,
:mod:`.replay`) over :mod:`.schema`; a field is one parameter (name, unit, range, default
source, doc). The ROS parameters, the CLI flags and the live view's controls are made
from these fields. See docs/architecture.md.
"""

from .driver import DriverSettings
from .recorder import RecorderSettings
from .replay import ReplaySettings
from .schema import Settings, SettingsError, setting
from .sim import SimSettings

__all__ = ['DriverSettings', 'RecorderSettings', 'ReplaySettings', 'Settings',
           'SettingsError', 'SimSettings', 'setting']
