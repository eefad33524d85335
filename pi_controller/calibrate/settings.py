"""Save calibration results into the TOML config file, one key's line at a time.

Only the lines of the keys being saved change; comments, order and every other line stay as
they are. A key missing from its section is added under the section's header; a missing
section is appended. A file that does not exist yet starts as a copy of
``deploy/ugv.example.toml`` (every key documented), or empty when the package was installed
without it. The merged settings are validated with :meth:`Config.from_dict` BEFORE anything is
written, so a bad value leaves the file untouched and raises :class:`ConfigError`.
"""

import json
import os
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path

from pi_controller.config import Config, ConfigError, load_config

EXAMPLE_CONFIG = Path(__file__).resolve().parents[2] / "deploy" / "ugv.example.toml"

Value = bool | int | float | str


def toml_value(value: Value) -> str:
    """``value`` spelled as a TOML literal (floats with at most 6 significant decimals)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        text = repr(round(value, 6))
        return text if any(c in text for c in ".en") else text + ".0"
    return json.dumps(value)


def save_settings(path: str | Path, values: Mapping[str, Value]) -> Config:
    """Write ``values`` (``{"section.key": value}``) into the config file at ``path``.

    Returns the configuration the file now holds. Raises :class:`ConfigError` (file untouched)
    when the result would not be a valid configuration.
    """
    path = Path(path)
    if path.exists():
        text = path.read_text(encoding="utf-8")
    else:
        text = EXAMPLE_CONFIG.read_text(encoding="utf-8") if EXAMPLE_CONFIG.exists() else ""
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), "", f"not valid TOML, not rewritten: {exc}") from None
    for dotted, value in values.items():
        section, _, key = dotted.partition(".")
        table.setdefault(section, {})[key] = value
    Config.from_dict(table, str(path))
    lines = text.splitlines(keepends=True)
    for dotted, value in values.items():
        section, _, key = dotted.partition(".")
        lines = _set_line(lines, section, key, toml_value(value))
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text("".join(lines), encoding="utf-8")
    os.replace(temporary, path)
    return load_config(path)


_HEADER = re.compile(r"^\s*\[([A-Za-z0-9_.-]+)\]\s*(#.*)?$")


def _set_line(lines: list[str], section: str, key: str, literal: str) -> list[str]:
    """``lines`` with ``key = literal`` in ``[section]``: its line replaced, or added."""
    assignment = re.compile(rf"^(\s*{re.escape(key)}\s*=\s*)([^#\r\n]*?)(\s*#[^\r\n]*)?(\r?\n)?$")
    header_at = None
    for index, line in enumerate(lines):
        header = _HEADER.match(line)
        if header:
            if header_at is not None:
                break
            if header.group(1) == section:
                header_at = index
            continue
        match = assignment.match(line) if header_at is not None else None
        if match:
            prefix, _, comment, newline = match.groups()
            lines[index] = f"{prefix}{literal}{comment or ''}{newline or ''}"
            return lines
    if header_at is None:
        if lines and not lines[-1].endswith("\n"):
            lines[-1] += "\n"
        return [*lines, f"\n[{section}]\n", f"{key} = {literal}\n"]
    return [*lines[:header_at + 1], f"{key} = {literal}\n", *lines[header_at + 1:]]
