"""``python -m warpcell`` is the ``warpcell`` command."""

import sys

from warpcell.cli import main

sys.exit(main())
