"""drake_ff: the robust feedforward compensator of the PUMA560, on Drake.

A PUMA560 arm driven through the armature voltages of its six DC motors, with
no computed-torque term: per joint an inner state feedback (K, k0), a
feedforward branch that inverts it, and an outer loop (mu, disturbance model of
order p) that rejects the arm's load torques. See README.md.
"""

__version__ = "0.1.0"
