"""``python -m mountopt.bench``."""

import sys

from mountopt.bench.runner import main

if __name__ == "__main__":
    sys.exit(main())
