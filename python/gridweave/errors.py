"""Exceptions of gridweave: every failure on user input says what was wrong and what is allowed."""


class Error(Exception):
    """Base class of gridweave's errors."""


class UsageError(Error, ValueError):
    """An argument is outside its allowed range (the command exits 2)."""


class FormatError(Error, ValueError):
    """A file is malformed, truncated or mislabelled (the command exits 1)."""
