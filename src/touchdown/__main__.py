"""``python -m touchdown``."""

import sys

from touchdown.cli import main

sys.exit(main())
