"""``python -m wigwag.learn.shipped``: rebuild the shipped models (``make models``)."""

import sys

from wigwag.learn.shipped import main

sys.exit(main())
