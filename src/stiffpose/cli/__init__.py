"""The ``stiffpose`` command line (typer): ``app`` and ``main``."""

from stiffpose.cli.app import app, main

__all__ = ["app", "main"]
