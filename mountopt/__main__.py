"""``python -m mountopt`` is the same as the ``mountopt`` command."""

import sys

from mountopt.cli import main

if __name__ == "__main__":
    sys.exit(main())
