"""The grid world as a Gymnasium environment (to come: issue on Gymnasium)."""


def register() -> None:
    """Register ``aql/FailGrid-v0`` with Gymnasium (nothing yet)."""
