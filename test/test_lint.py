"""Lint (pycodestyle, pyflakes, pep257 docstrings, import order) is part of the suite."""

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_check_passes():
    ruff = shutil.which('ruff') or str(Path(sys.executable).parent / 'ruff')
    targets = [p for p in ('ipmc_motor_ros', 'test', 'benchmarks', 'launch', 'setup.py')
               if (ROOT / p).exists()]
    proc = subprocess.run([ruff, 'check', '--no-cache', *targets], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
