"""Lint (pycodestyle, pyflakes, pep257 docstrings, import order) is part of the suite."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_check_passes():
    ruff = shutil.which('ruff') or str(Path(sys.executable).parent / 'ruff')
    targets = [p for p in ('ipmc_motor_ros', 'test', 'benchmarks', 'launch', 'setup.py')
               if (ROOT / p).exists()]
    proc = subprocess.run([ruff, 'check', '--no-cache', *targets], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_nothing_points_outside_the_repository():
    # the model notes and the paper are read, not referenced: the repository carries its own
    # (docs/model.md), and no file names a path or a document outside it
    tracked = subprocess.run(['git', 'ls-files'], cwd=ROOT, capture_output=True, text=True,
                             timeout=60).stdout.split()
    outside = ('MODEL_NOTES', '../shared', 'shared/reference', 'ipmc_motor_paper.md')
    bad = []
    for name in tracked:
        path = ROOT / name
        if path.suffix not in {'.py', '.md', '.yaml', '.yml', '.txt', '.cfg', '.xml', '.sh'} \
                and path.name != 'run':
            continue
        text = path.read_text(errors='replace')
        bad += [f'{name}: {word}' for word in outside if word in text
                and name != 'test/test_lint.py']
    assert not bad, bad
    assert (ROOT / 'docs' / 'model.md').is_file()


def test_every_package_is_tracked():
    # a package folder whose __init__.py git ignores installs from a work tree but not from
    # a clean clone (it happened: a .gitignore pattern for the demo's runs/ output)
    tracked = set(subprocess.run(['git', 'ls-files'], cwd=ROOT, capture_output=True,
                                 text=True, timeout=60).stdout.split())
    for init in (ROOT / 'ipmc_motor_ros').rglob('__init__.py'):
        if '__pycache__' not in init.parts:
            assert str(init.relative_to(ROOT)) in tracked, f'{init} is not in git'
    for module in (ROOT / 'ipmc_motor_ros').rglob('*.py'):
        assert (module.parent / '__init__.py').is_file(), f'{module}: no package'


def test_no_test_module_imports_another():
    # each test folder runs alone: shared helpers live in test/ (ros_fixtures, node_harness,
    # geometry_check), never in another folder's test module
    for path in (ROOT / 'test').rglob('test_*.py'):
        for line in path.read_text().splitlines():
            words = line.split()
            assert not (words[:1] in (['from'], ['import']) and len(words) > 1
                        and words[1].startswith('test_')), f'{path}: {line.strip()}'


@pytest.mark.slow          # (about 10 s cold: the full suite checks it, the fast lane not)
def test_mypy_is_strict_on_the_model_and_the_settings(tmp_path):
    # setup.cfg holds the configuration and the few per-module allowances (numba's and
    # scikit-fem's untyped decorators and returns)
    proc = subprocess.run([sys.executable, '-m', 'mypy', '--strict', '--cache-dir',
                           str(tmp_path / 'mypy'), 'ipmc_motor_ros/model',
                           'ipmc_motor_ros/settings'],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert 'Success: no issues found' in proc.stdout
