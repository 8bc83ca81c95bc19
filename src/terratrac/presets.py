"""Layer 2: TOML presets shipped in ``terratrac/data`` and user TOML files, read alike."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from terratrac.errors import InputError


def preset_names_in(folder: str) -> list[str]:
    """Names of the ``.toml`` presets in ``terratrac/data/<folder>``, sorted."""
    path = resources.files("terratrac") / "data" / folder
    return sorted(p.name.removesuffix(".toml") for p in path.iterdir() if p.name.endswith(".toml"))


def read_preset_or_file(
    name_or_path: str | Path,
    folder: str,
    kind: str,
    error: type[InputError] = InputError,
) -> tuple[dict[str, Any], str]:
    """Parse a preset of ``terratrac/data/<folder>`` by name, or a TOML file by path.

    Parameters
    ----------
    name_or_path
        A preset name or a path to a ``.toml`` file.
    folder
        The preset folder under ``terratrac/data``.
    kind
        What it is (``"robot"``, ``"scenario"``), for messages.
    error
        The :class:`~terratrac.errors.InputError` subclass to raise.

    Returns
    -------
    tuple
        The parsed mapping and its source for messages (``preset 'x'`` or the path).

    Raises
    ------
    InputError
        (of type ``error``) if the name is unknown, the file is missing or
        unreadable, or it is not valid TOML.
    """
    text = str(name_or_path)
    names = preset_names_in(folder)
    if text in names:
        ref = resources.files("terratrac") / "data" / folder / f"{text}.toml"
        raw, source = ref.read_text(encoding="utf-8"), f"{kind} preset '{text}'"
    else:
        path = Path(text)
        if path.suffix != ".toml" and not path.exists():
            known = ", ".join(names)
            raise error(f"unknown {kind} '{text}' (presets: {known}; or give a .toml file)")
        try:
            raw, source = path.read_text(encoding="utf-8"), str(path)
        except FileNotFoundError:
            raise error(f"{kind} file not found", source=text) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise error(f"cannot read {kind} file: {exc}", source=text) from None
    try:
        return tomllib.loads(raw), source
    except tomllib.TOMLDecodeError as exc:
        raise error(f"not valid TOML: {exc}", source=source) from None
