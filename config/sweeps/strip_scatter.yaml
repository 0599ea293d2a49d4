# Monte Carlo over strip scatter: the paper's Table 3 differs by up to 3 % between samples.
# Each point draws Ye and the diffusion resistance Rc about their Table 1 values with a
# 1 % standard deviation (3 % is a 3-sigma sample), for all four strips together (the
# model has one set of constants for the four strips: sample-to-sample scatter, not
# strip-to-strip), each point from its own seeded stream.
name: strip_scatter
model_config: paper_stepping
duration_s: 25.0
seed: 7
samples: 16
grid:
  drive.amplitude_v: {values: [0.9, 1.0]}
random:
  actuator.constants.youngs_modulus_pa: {scatter: {relative_std: 0.01}}
  actuator.constants.diffusion_resistance_ohm: {scatter: {relative_std: 0.01}}
