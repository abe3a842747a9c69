"""``python -m drake_ff`` is the ``drake-ff`` command."""

import sys

from drake_ff.cli import main

sys.exit(main())
