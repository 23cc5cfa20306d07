"""``python -m rollerbattery.cli``: the console entry point."""

from . import main

main()
