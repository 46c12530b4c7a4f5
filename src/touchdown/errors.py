"""The one exception type for bad input: its message is the single line a user sees."""


class TouchdownError(ValueError):
    """Bad input (a malformed terrain file, an unknown policy, a parameter out of range)."""
