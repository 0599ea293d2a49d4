"""How many examples the suite's fuzz properties draw (test/fuzz), in one place.

150 per property, the same ones on every run (test/conftest.py fixes the draw); the
properties that run a model file, a damaged bag or a running node take a third.
``IPMC_FUZZ_EXAMPLES`` sets it: benchmarks/fuzz_wide.py draws 20,000, at random.
"""

import os

EXAMPLES = int(os.environ.get('IPMC_FUZZ_EXAMPLES', '150'))
