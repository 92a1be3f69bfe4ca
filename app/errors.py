"""Exceptions shared by the CLI layers."""


class UserError(Exception):
    """Bad input: reported as one clear message with exit code 2."""
