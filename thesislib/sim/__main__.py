"""``python -m thesislib.sim [--scale quick|full] [--threads N] [--overwrite]``: the sweep."""

import sys

from .sweep import main

sys.exit(main())
