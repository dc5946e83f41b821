"""`python -m mjfinger` and the `mjfinger` command: BLAS held to one thread before numpy
loads (mjfinger.core.blas), then mjfinger.cli."""

import sys

from mjfinger.core.blas import hold_blas_to_one_thread

hold_blas_to_one_thread()

from mjfinger.cli import main  # noqa: E402  (numpy loads here, after the setting)

if __name__ == "__main__":
    sys.exit(main())
