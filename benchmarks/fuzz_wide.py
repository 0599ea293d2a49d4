"""The suite's fuzz properties (test/fuzz) with many more examples: the slow, wide fuzz.

Usage: ``python benchmarks/fuzz_wide.py [--examples N]`` (default 20,000 per property; the
suite runs 150; the damaged-bag, model-file and running-node parameter-set properties
take a third of N), drawn at random (the suite's draw is fixed). Prints
each property's outcome and the time taken; exits 1 on a failure (hypothesis prints the
smallest failing example).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--examples', type=int, default=20000)
    args = ap.parse_args()
    env = dict(os.environ, IPMC_FUZZ_EXAMPLES=str(args.examples), IPMC_FUZZ_RANDOM='1',
               PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / 'test')]))
    t0 = time.monotonic()
    code = subprocess.call([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                            str(ROOT / 'test' / 'fuzz'), '--durations=0'], env=env, cwd=ROOT)
    print(f'{args.examples} examples per property: exit {code} in '
          f'{time.monotonic() - t0:.0f} s')
    return code


if __name__ == '__main__':
    sys.exit(main())
