# The pull-out curve: the largest load torque at which no stage is lost, against the step
# rate (2 / Ts), from a grid of periods x loads (52 points of 50 s).
#   ipmc-motor sweep config/sweeps/pull_out.yaml && ipmc-motor sweep plot runs/pull_out/results.parquet
name: pull_out
model_config: paper_stepping
duration_s: 50.0
grid:
  drive.period_s: {values: [10.5, 12.5, 16.0, 25.0]}
  rotor.load_torque_nm: {start: 0.0, stop: 6.0e-7, count: 13}
