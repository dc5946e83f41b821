"""`python -m mjfinger` = the `mjfinger` command."""

import sys

from mjfinger.cli import main

sys.exit(main())
