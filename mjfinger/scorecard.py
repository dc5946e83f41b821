"""`python -m mjfinger.scorecard`: an alias of the reproduction study (mjfinger.study.scorecard), kept
because docs/interface.md names this command."""

import sys

from mjfinger.study.scorecard import main

if __name__ == "__main__":
    sys.exit(main())
