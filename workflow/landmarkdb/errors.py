"""Errors that carry a message for the user: which file, which row or key, what is wrong."""


class InputError(Exception):
    """Bad input (data file, config value). Stage scripts turn it into one log line and exit 1."""

    def __init__(self, source: str, message: str):
        self.source = str(source)
        super().__init__(f"{self.source}: {message}")
