"""The parameter tables of the docs say what the settings declare.

docs/nodes.md lists every sim_node and driver_node parameter with its type, unit, default
and range, docs/recording.md every recorder_node parameter with its default. They are
written by hand (each row has notes no field holds); this reads them back and checks them
against the settings fields: the same names, and where a row states a type, a unit, a
plain default or a range, the field's.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ipmc_motor_ros.model.motor import load_motor_config
from ipmc_motor_ros.ros import fault_params as fp
from ipmc_motor_ros.settings import DriverSettings, RecorderSettings, SimSettings

DOCS = Path(__file__).resolve().parents[2] / 'docs'
KIND_WORDS = {'double': 'double', 'integer': 'integer', 'string': 'string', 'bool': 'bool',
              'double[]': 'double_array', 'string[]': 'string_array'}


def table_after(path, heading):
    """Return the rows ``[cells]`` of the first parameter table under ``heading``."""
    lines = path.read_text().splitlines()
    start = lines.index(heading)
    head = next(i for i in range(start, len(lines)) if lines[i].startswith('| parameter'))
    rows = []
    for line in lines[head + 2:]:
        if not line.startswith('|'):
            break
        cells = [c.strip() for c in re.split(r'(?<!\\)\|', line)[1:-1]]
        rows.append(cells)
    return rows


def names_of(cell):
    return re.findall(r'`([^`]+)`', cell)


def number(text):
    text = text.strip()
    m = re.fullmatch(r'2\^(\d+)(-1)?', text)
    if m:
        return 2 ** int(m[1]) - (1 if m[2] else 0)
    return float(text)


def documented(rows):
    """Return ``{name: cells}``, a row naming several parameters counted for each."""
    return {name: cells for cells in rows for name in names_of(cells[0])}


def sim_names():
    leaves = [f'fault.<actuator>.{leaf}' for leaf, _, _ in fp.ACTUATOR_FAULTS]
    return {s.name for s in SimSettings.specs()} | set(leaves)


@pytest.mark.parametrize('heading, cls, names', [
    ('## sim_node', SimSettings, sim_names),
    ('## driver_node', DriverSettings, lambda: {s.name for s in DriverSettings.specs()})])
def test_the_node_tables_hold_every_parameter_with_its_type_unit_default_and_range(
        heading, cls, names):
    rows = documented(table_after(DOCS / 'nodes.md', heading))
    assert set(rows) == names()
    shipped = cls.shipped_defaults()
    from_model = cls.model_defaults(load_motor_config('paper_stepping'))   # (the default)
    for spec in cls.specs():
        kind_unit, default, notes = rows[spec.name][1:4]
        kind, _, unit = kind_unit.partition(',')
        assert KIND_WORDS[kind.strip()] == spec.kind, spec.name
        assert unit.replace('(wall)', '').strip() == spec.unit, (spec.name, unit)
        assert default.startswith('model:') == bool(spec.model_default), (spec.name, default)
        if default.startswith('model:') and spec.kind == 'double':
            # the value in parentheses: paper_stepping's
            assert number(default.rsplit('(', 1)[1].rstrip(')')) == from_model[spec.name], \
                (spec.name, default)
        elif spec.name in shipped and spec.kind in ('double', 'integer'):
            assert number(default.split()[0]) == shipped[spec.name], (spec.name, default)
        elif spec.name in shipped and spec.kind == 'bool':
            assert default.split()[0] == str(shipped[spec.name]).lower(), spec.name
        m = re.match(r'\[([^,\]]+), ([^\]]+)\]', notes)
        if m and spec.kind in ('double', 'integer'):
            assert (number(m[1]), number(m[2])) == (spec.low, spec.high), (spec.name, notes)
        assert ('read-only' in notes) == spec.read_only, (spec.name, notes)


def test_the_recorder_table_holds_every_parameter_with_its_default():
    rows = documented(table_after(DOCS / 'recording.md', '## Record'))
    assert set(rows) == {s.name for s in RecorderSettings.specs()}
    shipped = RecorderSettings.shipped_defaults()
    for spec in RecorderSettings.specs():
        default = rows[spec.name][1].strip('`').split()[0]
        if spec.kind in ('double', 'integer'):
            assert number(default) == shipped[spec.name], spec.name
        elif spec.kind == 'bool':
            assert default == str(shipped[spec.name]).lower(), spec.name
