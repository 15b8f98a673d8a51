"""``python -m stiffpose.cli``."""

from stiffpose.cli.app import main

main()
