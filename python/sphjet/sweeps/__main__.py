"""``python -m sphjet.sweeps JOB_JSON``: one run of a sweep in its own process (``child``)."""

import sys

from .child import main

sys.exit(main(sys.argv[1:]))
