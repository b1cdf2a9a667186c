"""``python -m gridweave.cli``."""

import sys

from gridweave.cli import main

sys.exit(main())
