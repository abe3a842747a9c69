"""The drake-ff sub-commands, one module each (see drake_ff.cli)."""
