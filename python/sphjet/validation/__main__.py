"""``python -m sphjet.validation``: the same as ``sphjet validate``."""

import sys

from .cli import main

sys.exit(main())
