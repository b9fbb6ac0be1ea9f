"""What the scene and parameter files share: reading TOML with located errors, writing values exactly.

Reading uses the standard library's :mod:`tomllib`. The files are simple
(tables of numbers, strings, booleans and flat arrays), so writing them is
done here rather than with a third-party writer; floats are written with
``repr``, which round-trips every double exactly.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
import os
import re
import tomllib

from .._core.errors import AfmEhdError

__all__ = ["TomlFileError", "load_toml", "toml_value", "toml_key", "check_new_file"]


class TomlFileError(AfmEhdError, ValueError):
    """A scene or parameter file that cannot be used.

    Attributes
    ----------
    path : str
        The file (``"<string>"`` for text that came from no file).
    key : str
        Key path of the offending entry, e.g. ``"wall.youngs_modulus"`` or
        ``"surface_forces[1].potential"``; empty for the file as a whole.
    reason : str
        What is wrong and what is allowed.
    """

    def __init__(self, path: str, key: str, reason: str):
        self.path, self.key, self.reason = str(path), key, reason
        super().__init__(f"{self.path}: {key + ': ' if key else ''}{reason}")


def load_toml(text: str, source: str, error=TomlFileError) -> dict:
    """Parse TOML text; a syntax error becomes ``error`` (a :class:`TomlFileError`) naming ``source`` and the line."""
    if not isinstance(text, str):
        raise TypeError(f"TOML text must be a str, got {type(text).__name__}")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(source, "", f"not valid TOML: {exc}") from None


def read_text(path, error=TomlFileError) -> tuple[str, str]:
    """(text, name) of a file; FileNotFoundError / IsADirectoryError / TomlFileError (not UTF-8) by name."""
    name = os.fspath(path)
    if os.path.isdir(name):
        raise IsADirectoryError(f"{name} is a directory, not a TOML file")
    if not os.path.exists(name):
        raise FileNotFoundError(f"{name} does not exist")
    try:
        with open(name, encoding="utf-8") as fh:
            return fh.read(), name
    except UnicodeDecodeError as exc:
        raise error(name, "", f"not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None


def check_new_file(path, overwrite: bool) -> str:
    """The path of a file about to be written: refuse a directory, a missing folder or (unless asked) an existing file."""
    name = os.fspath(path)
    if os.path.isdir(name):
        raise IsADirectoryError(f"{name} is a directory")
    if os.path.exists(name) and not overwrite:
        raise FileExistsError(f"{name} already exists; pass overwrite=True to replace it")
    parent = os.path.dirname(os.path.abspath(name))
    if not os.path.isdir(parent):
        raise FileNotFoundError(f"cannot create {name}: the directory {parent} does not exist")
    return name


def write_text(path, text: str, overwrite: bool) -> None:
    """Write ``text`` to ``path`` through a temporary file, so a failed write never leaves half a file."""
    name = check_new_file(path, overwrite)
    tmp = f"{name}.partial-{os.getpid()}"
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        if not overwrite and os.path.exists(name):  # appeared meanwhile: do not replace someone else's file
            raise FileExistsError(f"{name} already exists; pass overwrite=True to replace it")
        os.replace(tmp, name)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def toml_key(key: str) -> str:
    return key if _BARE_KEY.match(key) else toml_string(key)


def toml_string(s: str) -> str:
    out = s.replace("\\", "\\\\").replace('"', '\\"')
    out = "".join(c if c >= " " or c == "\t" else f"\\u{ord(c):04x}" for c in out)
    return f'"{out}"'


def toml_value(value) -> str:
    """One TOML value: bool, int, float (exact), string, a flat array of these, or an inline table."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):  # inline table (a viscoelastic wall's modulus)
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {type(value).__name__} {value!r} to TOML")
