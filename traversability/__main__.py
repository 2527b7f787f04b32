"""``python -m traversability COMMAND ...``: the same command line as ``trav``."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
