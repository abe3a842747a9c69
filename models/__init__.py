"""Data files of drake_ff, installed as the package ``drake_ff.models``.

One folder per shipped robot (a model file, a motor file, a ``robot.yaml``
descriptor and the script that generates the model from cited numbers).
"""
