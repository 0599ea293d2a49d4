# Strip mechanics (read by ipmc_motor_ros.model.reduced.load_mechanics); each motor YAML
# gives its own rotor.
# Plain YAML, SI units in the key names. Write floats with a dot and a signed exponent
# (6.2e+8): YAML 1.1 reads 0.62e9 or 1e9 as a string.

strip:
  # (Young's modulus: Table 1's Ye, from actuator.yaml's constants, the one source.)
  # Assumption: the paper gives none. 0.3 is a common choice for Nafion-based IPMC in FE
  # studies (hydrated polymer may be nearer 0.4-0.45). With the eigen-curvature load the
  # stress-free arc does not depend on it; the tip stiffness changes by a few percent.
  poisson_ratio: 0.3
  # Assumption: the paper gives none. Roughly 2000 kg/m^3 for a hydrated Nafion IPMC with
  # platinum electrodes (a round figure, not a measurement). It only sets the strip's
  # natural frequencies (first bending mode of sample 1: 11.8 Hz at nu 0, 12.0 Hz at 0.3).
  density_kg_m3: 2000.0

model:
  # Named strip resolution of ipmc_motor_ros.model.fem.RESOLUTIONS
  # (default: 24 x 2 x 1 quadratic 27-node hexahedra, 2205 DOFs).
  resolution: default
  # Bending/torsion modes kept in the reduced model (plus 2 static-correction vectors).
  n_modes: 6
  # Rayleigh damping ratio matched at the first two modes (on top of the backward-Euler
  # numerical damping, about w dt / 2 per mode).
  damping_ratio: 0.02
  # The strips' time scheme in the motor: backward_euler (L-stable: it damps what a step
  # cannot resolve, as the stiff static-correction vectors after a contact impact) or
  # midpoint (the implicit midpoint rule: an undamped strip keeps its energy; for free
  # vibration, where no contact rings it).
  time_scheme: backward_euler
  # Where the reduced-model basis is cached (~ is expanded).
  cache_dir: ~/.cache/ipmc_motor_ros
