"""``python -m thesislib.features [names ...] [--scale quick|full]``: build the datasets."""

import sys

from .dataset_store import main

sys.exit(main())
