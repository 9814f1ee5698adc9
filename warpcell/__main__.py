"""``python -m warpcell`` is the ``warpcell`` command."""

from warpcell.cli import entry

entry()
