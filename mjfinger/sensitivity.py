"""`python -m mjfinger.sensitivity`: an alias of a sweep's sensitivity report (mjfinger.study.sensitivity), kept
because docs/interface.md names this command."""

import sys

from mjfinger.study.sensitivity import main

if __name__ == "__main__":
    sys.exit(main())
