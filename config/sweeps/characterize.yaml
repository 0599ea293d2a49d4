# What `ipmc-motor characterize` runs (a stepper-motor datasheet): the open-loop drive at
# each period, unloaded and under a grid of load torques, three periods each. From it:
# speed against Ts (the unloaded points) and the pull-out curve (the largest load with no
# missed stage, against the step rate). The load grid's step (5e-9 N m) is the pull-out
# torque's resolution. `ipmc-motor characterize --periods ... --max-load ...` overrides
# the two axes.
name: characterize
model_config: paper_stepping
duration_periods: 3
grid:
  drive.period_s: {values: [10.0, 11.0, 12.5, 15.0, 20.0, 30.0]}
  rotor.load_torque_nm: {start: 0.0, stop: 2.0e-7, count: 41}
