"""Exception types of terratrac.

Every error a user can cause derives from :class:`TerratracError`; the CLI turns
these into one line on stderr and exit code 2.
"""

from __future__ import annotations


class TerratracError(Exception):
    """Base class of every error terratrac raises on purpose."""


class InputError(TerratracError, ValueError):
    """Bad user input: a file, a column, a value, a flag.

    Parameters
    ----------
    message
        What is wrong, in one line.
    source
        Where: a file name, flag or field (optional).
    line
        1-based line number in the file (optional).
    column
        Column name (optional).
    """

    def __init__(
        self,
        message: str,
        *,
        source: str | None = None,
        line: int | None = None,
        column: str | None = None,
    ) -> None:
        self.message = message
        self.source = source
        self.line = line
        self.column = column
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = []
        if self.source is not None:
            where.append(str(self.source))
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.column is not None:
            where.append(f"column '{self.column}'")
        prefix = ", ".join(where)
        return f"{prefix}: {self.message}" if prefix else self.message


class ConfigError(InputError):
    """A configuration value (TOML key, dict key or command-line flag) that is wrong.

    Raised by the configuration schema with the dotted path of the key
    (``tire.width_m``); the command line maps that path to its flag
    (``--width-m``) and re-raises with :meth:`for_flag`, so that every error
    names what the user typed.

    Parameters
    ----------
    message
        What is wrong, in one line.
    key
        Dotted key path of the value, e.g. ``"tire.width_m"`` (may be empty for
        the whole document).
    source
        The file or mapping the key was read from (optional).
    """

    def __init__(self, message: str, *, key: str = "", source: str | None = None) -> None:
        self.key = key
        super().__init__(message, source=source, column=None)

    def __str__(self) -> str:
        where = [str(self.source)] if self.source is not None else []
        if self.key:
            where.append(self.key)
        prefix = ": ".join(where)
        return f"{prefix}: {self.message}" if prefix else self.message

    def for_flag(self, flag: str) -> ConfigError:
        """Return the same error, naming the command-line ``flag`` instead of the key."""
        return ConfigError(self.message, key=flag, source=None)


class RobotError(ConfigError):
    """A robot or tire description that is missing, malformed or unphysical.

    A :class:`ConfigError` (it names the key path, e.g. ``tire.width_m``); kept
    as its own type so that code catching robot errors keeps working.
    """


class NoInformativeSamplesError(TerratracError):
    """The input had no sample from which the terrain could be estimated."""
