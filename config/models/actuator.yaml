# IPMC actuator model: the single source of its parameter defaults.
# constants: paper Table 1, converted to SI (names carry the unit).
# samples:   paper Table 2 (sample 1 is the default; only W and L differ between samples).
# (The time step is the caller's: a motor's physics.time_step_s, the CLI's --time-step.)
# Write floats with a dot and a signed exponent (6.2e+8): YAML 1.1 reads 6.2e8 as a string.
constants:
  faraday_c_per_mol: 96487.0                 # F
  gas_constant_j_per_mol_k: 8.3143           # R
  temperature_k: 300.0                       # T
  electrode_resistance_ohm: 15.0             # Ra
  diffusion_resistance_ohm: 20.0             # Rc
  leakage_y1_a_per_v: 2.0e-5                 # Y1 (0.02e-3 A/V)
  leakage_y2_a_per_v2: 1.0e-4                # Y2 (0.1e-3; Table 1 prints A/V)
  leakage_y3_a_per_v3: 5.0e-4                # Y3 (0.5e-3; Table 1 prints A/V)
  anion_concentration_mol_per_m3: 1091.0     # C-
  dielectric_permittivity_f_per_m: 5.36e-5   # kappa_e
  proton_concentration_mol_per_m3: 1.0e-6    # C_H+
  adsorption_constant_m3_per_mol: 8.0e+5     # K1
  coupling_constant_j_per_c: 0.1419          # alpha_0
  youngs_modulus_pa: 6.2e+8                  # Ye (0.62 GPa)
  adsorption_charge_c_per_m2: 1.05e-4        # q1 (0.0105 uC/cm^2)
  mechanical_time_constant_s: 0.6            # Tm
samples:
  1: {length_m: 0.037, width_m: 0.005, thickness_m: 1.8e-4}
  2: {length_m: 0.036, width_m: 0.005, thickness_m: 1.8e-4}
  3: {length_m: 0.033, width_m: 0.0065, thickness_m: 1.8e-4}
default_sample: 1
