"""``python -m gtsctl ...``: the ``gtsctl`` command (:func:`gtsctl.cli.main`), for an install without the script."""

import sys

from gtsctl.cli import main

if __name__ == "__main__":
    sys.exit(main())
