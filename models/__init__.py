"""Data files of drake_ff, installed as the package ``drake_ff.models``.

The PUMA560 model, its generator, the motor parameters and the paper's tables.
"""
