"""``python -m cooptraj.evaluate``: see :mod:`cooptraj.evaluate.cli`."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
