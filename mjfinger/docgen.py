"""`python -m mjfinger.docgen`: an alias of `mjfinger docs` (mjfinger.study.docgen), kept
because docs/interface.md names this command."""

import sys

from mjfinger.study.docgen import main

if __name__ == "__main__":
    sys.exit(main())
