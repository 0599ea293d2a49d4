"""A changed copy of a shipped motor YAML, written where a test can load it by path."""

from pathlib import Path
from typing import Any, Callable

import yaml

from ipmc_motor_ros.model.config import config_dir


def motor_yaml(path: Path, edit: Callable[[dict[str, Any]], None],
               base: str = 'paper_stepping') -> Path:
    """Write ``base``'s motor YAML, changed in place by ``edit(data)``, to ``path``.

    The actuator and mechanics files it names are made absolute (they are relative to the
    shipped directory), so the copy loads from anywhere.
    """
    src = config_dir() / 'models' / f'{base}.yaml'
    data = yaml.safe_load(src.read_text())
    for key in ('actuator', 'mechanics'):
        data[key]['config'] = str(src.parent / data[key]['config'])
    edit(data)
    path.write_text(yaml.safe_dump(data))
    return path
