"""How data files (robots, gaits) are read, validated and written safely.

One place turns YAML and pydantic errors into messages that name the file, the field and what
was expected, and one place writes files atomically (write to a temporary file, then rename).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any, TypeVar

import pydantic
import yaml

Model = TypeVar("Model", bound=pydantic.BaseModel)


class DataFileError(ValueError):
    """A data file is missing, is not valid YAML, or does not match its schema."""


def describe_validation_error(error: pydantic.ValidationError, prefix: str = "") -> str:
    """One line per problem: `field.path: message (got value)`."""
    lines = []
    for problem in error.errors():
        field = ".".join(str(part) for part in problem["loc"]) or "(top level)"
        got = problem.get("input")
        shown = "" if isinstance(got, dict) else f" (got {got!r})"
        message = problem["msg"].removeprefix("Value error, ")
        lines.append(f"{prefix}{field}: {message}{shown}")
    return "\n".join(lines)


SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""PyYAML's safe loader, in C (libyaml) where the wheel has it: a shipped odometry calibration
(1920 kernel centres, 190 KB) loads in 0.05 s instead of 0.26 s, validation included."""


def read_yaml(path: str | os.PathLike[str]) -> Any:
    """Parse a YAML file, with errors that name the file (and the line where YAML knows it)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DataFileError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise DataFileError(f"{path}: cannot be read: {error}") from None
    try:
        return yaml.load(text, Loader=SAFE_LOADER)
    except yaml.YAMLError as error:
        raise DataFileError(f"{path}: not valid YAML: {error}") from None


def load_model(model: type[Model], path: str | os.PathLike[str]) -> Model:
    """Read a YAML file and validate it against a pydantic model."""
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise DataFileError(f"{path}: expected a mapping of fields, got {type(data).__name__}")
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as error:
        raise DataFileError(
            f"{path}: invalid {model.__name__}:\n" + describe_validation_error(error, "  ")
        ) from None


def write_atomically(path: str | os.PathLike[str], content: str | bytes) -> None:
    """Write text or bytes so that readers see the old file or the whole new one, never a part."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    descriptor, temporary = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    data = content.encode("utf-8") if isinstance(content, str) else content
    try:
        # mkstemp makes the file private; keep the old file's mode, or the usual 0644.
        mode = path.stat().st_mode & 0o777 if path.exists() else 0o644
        os.fchmod(descriptor, mode)
        with os.fdopen(descriptor, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def dump_yaml(data: Any, header: str = "") -> str:
    """YAML text for plain data, keys in the order given, with an optional comment header."""
    body = yaml.safe_dump(data, sort_keys=False, default_flow_style=None, allow_unicode=True)
    comment = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    return comment + body
