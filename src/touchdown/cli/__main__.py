"""``python -m touchdown.cli``."""

import sys

from touchdown.cli import main

sys.exit(main())
