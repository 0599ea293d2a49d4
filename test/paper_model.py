"""The shipped paper_literal motor's parts, for tests of the FEM and strip layers.

The paper's Table 2 strip (sample 1), the strip material (Ye of Table 1, nu and rho of
mechanics.yaml) and Table 4's rotor ring, all read from config/models (their one home).
"""

from dataclasses import replace

from ipmc_motor_ros.model.motor import load_motor_config

LITERAL = load_motor_config('paper_literal')
#: Table 2, sample 1.
GEOM = LITERAL.actuator.geometry
#: The strip material and the reduced model's settings (mechanics.yaml).
MECH = LITERAL.mechanics
MAT = MECH.material
#: The material with nu = 0 (the Euler-Bernoulli beam's assumption).
NU0 = replace(MAT, poisson_ratio=0.0)
#: Table 4's rotor ring.
TABLE4_ROTOR = LITERAL.rotor
