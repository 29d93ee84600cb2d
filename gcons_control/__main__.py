"""``python -m gcons_control``: the ``gcons-control`` console script."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
