"""``python -m cooptraj.export``: see :mod:`cooptraj.export.cli`."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
