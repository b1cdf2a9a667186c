"""``python -m gridweave``."""

import sys

from gridweave.cli import main

sys.exit(main())
