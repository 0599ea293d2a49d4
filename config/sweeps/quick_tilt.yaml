# A small study (about 10 s on 2 cores): paper_stepping's stepping against the strips'
# tilt and the drive period, 12 points of 25 s (two periods at 12.5 s).
#   ipmc-motor sweep config/sweeps/quick_tilt.yaml --out runs/quick_tilt.parquet
#   ipmc-motor sweep plot runs/quick_tilt.parquet
name: quick_tilt
model_config: paper_stepping
duration_s: 25.0
start: clear          # each point from the nearest rotor angle clear of the strips
grid:
  stator.tilt_deg: {values: [3.0, 4.5, 6.0, 7.0]}
  drive.period_s: {values: [10.0, 12.5, 16.0]}
