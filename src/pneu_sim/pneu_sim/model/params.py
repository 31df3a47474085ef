"""Parameter dataclasses and the ROS 2 parameter-file loader.

All model, valve, hand, environment and controller parameters live in
``params/*.yaml`` in ROS 2 parameter-file form::

    /**:                      # or a node name, e.g. pneu_slave
      ros__parameters:
        plant:
          mass_kg: 0.5
          ...

The same files are read by ``ros2 run ... --params-file`` on a Jazzy machine
and by this loader everywhere else.  Values are never literals in code: the
dataclasses below have no defaults for physical quantities.

Every dataclass validates itself in ``__post_init__`` and raises
:class:`InvalidField` naming the field; :func:`build` turns that, a missing key
or an unknown key into a :class:`~pneu_sim.base.errors.ParameterError` naming the
file and the dotted key.
"""
from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import math
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

from pneu_sim.base.errors import ParameterError

T = TypeVar("T")


class InvalidField(ValueError):
    """A dataclass field holds an out-of-range value."""

    def __init__(self, field: str, reason: str) -> None:
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}")


def positive(obj: Any, *names: str) -> None:
    """Raise :class:`InvalidField` unless each named field is finite and > 0."""
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise InvalidField(name, f"must be a finite number > 0, got {value!r}")


def non_negative(obj: Any, *names: str) -> None:
    """Raise :class:`InvalidField` unless each named field is finite and >= 0."""
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise InvalidField(name, f"must be a finite number >= 0, got {value!r}")


def finite(obj: Any, *names: str) -> None:
    """Raise :class:`InvalidField` unless each named field is a finite number."""
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise InvalidField(name, f"must be a finite number, got {value!r}")


# --------------------------------------------------------------------------
# Locating and reading parameter files
# --------------------------------------------------------------------------

def params_dir() -> Path:
    """Directory holding the parameter files.

    ``$PNEU_PARAMS_DIR`` if set; else ``params/`` of the source checkout this
    module lives in; else the ``share/pneu_sim/params`` of a colcon install.
    """
    env = os.environ.get("PNEU_PARAMS_DIR")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidate = parent / "params"
        if (candidate / "plant.yaml").is_file():
            return candidate
    try:  # colcon/ament install
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("pneu_sim")) / "params"
    except Exception:  # pragma: no cover - only without a checkout and without ROS
        raise ParameterError("params/", "", "parameter directory not found; set PNEU_PARAMS_DIR") from None


def read_parameter_file(path: str | os.PathLike[str], node: str | None = None) -> dict[str, Any]:
    """Read a ROS 2 parameter file and return the merged ``ros__parameters``.

    Parameters
    ----------
    path : path-like
        The YAML file.
    node : str, optional
        Node name; its section overrides the ``/**`` wildcard section.

    Raises
    ------
    ParameterError
        If the file is missing, not YAML, or not in parameter-file form.
    """
    src = str(path)
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ParameterError(src, "", f"cannot read file ({exc.strerror})") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        where = f" at line {line + 1}" if line is not None else ""
        raise ParameterError(src, "", f"not valid YAML{where}") from None
    if not isinstance(doc, dict) or not doc:
        raise ParameterError(src, "", "expected a mapping 'NODE: {ros__parameters: {...}}'")
    merged: dict[str, Any] = {}
    keys = ["/**"] + ([node, "/" + node] if node else [])
    found = False
    for key in keys:
        section = doc.get(key)
        if section is None:
            continue
        if not isinstance(section, dict) or not isinstance(section.get("ros__parameters"), dict):
            raise ParameterError(src, key, "expected 'ros__parameters:' mapping")
        _deep_merge(merged, section["ros__parameters"])
        found = True
    if not found:
        raise ParameterError(src, "", f"no '/**' section{' or ' + repr(node) if node else ''}")
    _apply_overlay(merged)
    return merged


_OVERLAY: contextvars.ContextVar[Mapping[str, Any] | None] = contextvars.ContextVar("pneu_parameter_overlay",
                                                                                    default=None)


@contextlib.contextmanager
def parameter_overlay(values: Mapping[str, Any]) -> Iterator[None]:
    """Within the block, every parameter file read gives ``values`` (dotted names, ``safety.timeout_s``) instead
    of its own for the keys it has: a node's parameters set on its command line or in a ``--params-file``
    over the model files' (the file and key are still the ones an error names)."""
    token = _OVERLAY.set(dict(values))
    try:
        yield
    finally:
        _OVERLAY.reset(token)


def _apply_overlay(merged: dict[str, Any]) -> None:
    for dotted, value in (_OVERLAY.get() or {}).items():
        *path, leaf = dotted.split(".")
        node: Any = merged
        for key in path:
            node = node.get(key) if isinstance(node, dict) else None
            if node is None:
                break
        if isinstance(node, dict) and leaf in node:
            node[leaf] = value


def _deep_merge(into: dict[str, Any], other: Mapping[str, Any]) -> None:
    for key, value in other.items():
        if isinstance(value, Mapping) and isinstance(into.get(key), dict):
            _deep_merge(into[key], value)
        elif isinstance(value, Mapping):
            into[key] = {}
            _deep_merge(into[key], value)
        else:
            into[key] = value


def section(params: Mapping[str, Any], dotted: str, source: str) -> Mapping[str, Any]:
    """Return the nested mapping at ``dotted`` (``"environment.stiff"``)."""
    node: Any = params
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise ParameterError(source, dotted, "missing section")
        node = node[part]
    if not isinstance(node, Mapping):
        raise ParameterError(source, dotted, "expected a mapping")
    return node


def build(cls: type[T], mapping: Mapping[str, Any], source: str, prefix: str) -> T:
    """Construct the frozen dataclass ``cls`` from ``mapping``.

    Every field must be present (no silent defaults for physical values),
    unknown keys are refused (they are usually typos), numbers must be
    numbers, and the dataclass's own validation runs.

    Raises
    ------
    ParameterError
        Naming ``source`` and the dotted key ``prefix.field``.
    """
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}  # type: ignore[arg-type]
    for key in mapping:
        if key not in fields:
            raise ParameterError(source, f"{prefix}.{key}", "unknown key")
    kwargs: dict[str, Any] = {}
    for name, field in fields.items():
        if name not in mapping:
            if field.default is not dataclasses.MISSING or field.default_factory is not dataclasses.MISSING:
                continue
            raise ParameterError(source, f"{prefix}.{name}", "missing key")
        value = mapping[name]
        want = field.type if isinstance(field.type, str) else getattr(field.type, "__name__", "")
        if want == "float":
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                hint = ""
                if isinstance(value, str) and _looks_numeric(value):
                    hint = " (YAML reads this as text: write exponents with a dot and a sign, e.g. 5.2e+5)"
                raise ParameterError(source, f"{prefix}.{name}", f"expected a number, got {value!r}{hint}")
            value = float(value)
        elif want == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                raise ParameterError(source, f"{prefix}.{name}", f"expected an integer, got {value!r}")
        elif want.startswith("tuple"):
            if not isinstance(value, (list, tuple)) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
            ):
                raise ParameterError(source, f"{prefix}.{name}", "expected a list of numbers")
            value = tuple(float(v) for v in value)
        elif want == "str":
            if not isinstance(value, str):
                raise ParameterError(source, f"{prefix}.{name}", f"expected a string, got {value!r}")
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except InvalidField as exc:
        raise ParameterError(source, f"{prefix}.{exc.field}", exc.reason) from None


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def build_section(cls: type[T], params: Mapping[str, Any], dotted: str, source: str) -> T:
    """:func:`build` ``cls`` from the section ``dotted`` of ``params`` (read from ``source``)."""
    return build(cls, section(params, dotted, source), source, dotted)


def load_sections(cls: type[T], file: str | os.PathLike[str], **sections: tuple[type, str]) -> T:
    """``cls(name=...)`` with each ``name=(section class, dotted key)`` built from that section of ``file``.

    Raises
    ------
    ParameterError
        Naming the file and the dotted key.
    """
    params = read_parameter_file(file)
    return cls(**{name: build_section(part, params, dotted, str(file)) for name, (part, dotted) in sections.items()})


def load(cls: type[T], file: str | os.PathLike[str], dotted: str, node: str | None = None) -> T:
    """Read ``file`` and build ``cls`` from its section ``dotted``."""
    return build_section(cls, read_parameter_file(file, node), dotted, str(file))
