"""Errors a user can cause, reported as one clean line by the CLI."""


class ConfigError(ValueError):
    """A configuration or input file is invalid.

    ``source`` names the file (or ``--set``/CLI argument), ``field`` the dotted path inside it.
    """

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None) -> None:
        self.source = source
        self.field = field
        self.detail = message
        where = ": ".join(part for part in (source, field) if part)
        super().__init__(f"{where}: {message}" if where else message)
