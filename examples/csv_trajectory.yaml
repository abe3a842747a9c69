# A trajectory of your own, from a CSV file of joint-angle samples
# (t, q1..q6 per row; see examples/trajectory.csv). The samples are joined by
# a quintic spline (C4: jerk continuous, which the feedforward needs); the
# run starts held at the first row's angles, and after the last row the
# angles are held. The path is relative to this file, not to the folder you
# run from.
#
#   drake-ff simulate --config examples/csv_trajectory.yaml --out results/csv --plots
trajectory: !CsvFile
  path: trajectory.csv

simulation:
  duration: 2.0
