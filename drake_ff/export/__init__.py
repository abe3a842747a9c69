"""Export of the sampled compensator as dependency-free C99 (``drake-ff export``).

:mod:`.law` holds a sampled law as data and its plain-float reference,
:mod:`.bindings` builds the law of a drake_ff Drake controller in that
controller's order of operations, :mod:`.emit_c` writes it as C,
:mod:`.build` compiles and loads it, :mod:`.runs` records the Drake run and
runs the C code in the loop, :mod:`.writer` writes and checks the folder.
"""
