"""The fuzz properties' hypothesis profile.

They draw the same examples on every run of the suite (a clean clone's CI run is then the
run seen here, not a new draw); benchmarks/fuzz_wide.py sets IPMC_FUZZ_RANDOM=1 for its
wide, random search. (Here, not in test/conftest.py: only these tests use hypothesis, and
a run that deselects them never imports it.)
"""

import os

if os.environ.get('IPMC_FUZZ_RANDOM') != '1':
    from hypothesis import settings as _settings
    _settings.register_profile('suite', derandomize=True, database=None)
    _settings.load_profile('suite')
