"""The `ltsd` command line: thin layers over the package (one module per command group)."""

from ltsd.cli.main import main  # noqa: F401
