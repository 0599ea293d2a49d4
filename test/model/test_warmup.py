"""The README's setup leaves the compiled kernels cached (issue 13, item 4).

A fresh process of the installed package (what ``sim_node`` is after setup) loads every
kernel of the sim's start from numba's on-disk cache and compiles none: the start-up time
this buys is measured by ``benchmarks/bench_startup.py`` (cached 1.1 s to the first
joint_states, cold 50.6 s), not here.
"""

import json
import subprocess
import sys

PROBE = r'''
import json, numpy as np
from ipmc_motor_ros.model import motor_kernel, actuator
from ipmc_motor_ros.model.motor import MotorSimulator, load_motor_config
cfg = load_motor_config('paper_stepping')
sim = MotorSimulator(cfg)
sim.advance(cfg.time_step_s, 1, np.zeros(sim.n_actuators))     # sim_node's first call
sim.advance(cfg.time_step_s, 10, np.ones(sim.n_actuators))      # and its ticks
out = {}
for mod in (motor_kernel, actuator):
    for name in dir(mod):
        stats = getattr(getattr(mod, name), 'stats', None)
        if stats is not None and hasattr(stats, 'cache_hits'):
            out[f'{mod.__name__}.{name}'] = (sum(stats.cache_hits.values()),
                                             sum(stats.cache_misses.values()))
print(json.dumps({'file': motor_kernel.__file__, 'stats': out}))
'''


def test_after_setup_the_sims_first_step_compiles_nothing(tmp_path):
    proc = subprocess.run([sys.executable, '-c', PROBE], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert '/site-packages/' in got['file'], got['file']       # the installed copy
    used = {k: v for k, v in got['stats'].items() if v != [0, 0]}
    assert len(used) >= 4, used
    misses = {k: v for k, v in used.items() if v[1]}
    assert not misses, f'compiled at the first step (not cached by the setup): {misses}'
