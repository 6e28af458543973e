"""The error every bad demonstration file raises."""

from __future__ import annotations


class DemoDataError(ValueError):
    """A demonstration file that is missing, corrupt or disagrees with the rest.

    The message names the file and what is wrong with it.
    """
