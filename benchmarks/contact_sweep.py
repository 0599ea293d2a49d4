"""The suite's contact checks over every regime: the no-penetration sweep.

The suite (test/model/test_contact.py) runs one regime of each kind, the hardest of it;
this runs the whole list (every load, voltage, period, fault, tilt, friction and
direction the checks were written for, and every closed-loop case), each checked against
the test's own geometry: no strip into the rotor or into another strip, the strips'
length kept, no strip touching itself, the solver never failing, no strip leaving its
contact region. Usage: ``python benchmarks/contact_sweep.py`` (about 5 minutes here);
prints each case's outcome and time, and exits 1 on a failure. Run it after a change to
the strips, the contact or the solver.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    env = dict(os.environ, IPMC_CONTACT_SWEEP='all',
               PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / 'test')]))
    t0 = time.monotonic()
    code = subprocess.call(
        [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider', '-rA',
         str(ROOT / 'test' / 'model' / 'test_contact.py'), '-k',
         'no_penetration_in_any_regime or no_penetration_in_closed_loop', '--durations=0'],
        env=env, cwd=ROOT)
    print(f'contact sweep: exit {code} in {time.monotonic() - t0:.0f} s')
    return code


if __name__ == '__main__':
    sys.exit(main())
