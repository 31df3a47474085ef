"""Shared command-line plumbing: domain errors become one line and exit code 2."""
from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from pneu_sim.base.errors import PneuError


def run_command(command: Callable[[list[str] | None], int], argv: list[str] | None) -> int:
    """Run ``command(argv)``; a :class:`PneuError` prints one line and returns 2.

    Output piped into a reader that stops early (``... | head``) ends the
    command quietly with 141, as a shell tool would, instead of a traceback.
    """
    try:
        return command(argv)
    except PneuError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # Python flushes stdout again at exit; point it at /dev/null so that flush cannot fail too
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


def check_writable(argument: str, path: Path, suffix: str | None = None) -> None:
    """Refuse (exit 2) an output path whose directory does not exist or cannot be written."""
    from pneu_sim.base.errors import ScenarioError

    path = Path(path)
    if suffix is not None and path.suffix.lower() != suffix:
        raise ScenarioError(argument, f"{path} must end in {suffix}")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ScenarioError(argument, f"directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise ScenarioError(argument, f"directory {parent} is not writable")
    if path.is_dir():
        raise ScenarioError(argument, f"{path} is a directory")


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and rename (no partial output)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name + ".")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def json_safe(obj):
    """``obj`` with numpy scalars made Python ones and non-finite floats as the strings ``"inf"``,
    ``"-inf"``, ``"nan"`` (standard JSON has no such numbers)."""
    import math

    import numpy as np

    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else ("nan" if math.isnan(x) else ("inf" if x > 0 else "-inf"))
    return obj


def parse_delays(text: str, argument: str = "--delays") -> list[float]:
    """Comma-separated one-way delays, s, each in [0, 2] and increasing; else exit 2 naming ``argument``."""
    import math

    from pneu_sim.base.errors import ScenarioError

    try:
        delays = [float(x) for x in text.split(",")]
    except ValueError:
        raise ScenarioError(argument, f"not a list of numbers: {text!r}") from None
    if not all(math.isfinite(d) and 0.0 <= d <= 2.0 for d in delays):
        raise ScenarioError(argument, "each delay must be in [0, 2] s")
    if delays != sorted(delays) or len(set(delays)) != len(delays):
        raise ScenarioError(argument, "give increasing delays")
    return delays


def integer_in(flag: str, text: object, lo: int, hi: int) -> int:
    """``text`` as an integer in ``[lo, hi]``; a ScenarioError naming ``flag`` otherwise (exit 2, one line)."""
    from pneu_sim.base.errors import ScenarioError

    try:
        value = int(str(text))
    except ValueError:
        raise ScenarioError(flag, f"not an integer: {text!r}") from None
    if not lo <= value <= hi:
        raise ScenarioError(flag, f"must be in [{lo:g}, {hi:g}], got {value}")
    return value


def number_in(flag: str, text: object, lo: float, hi: float, unit: str = "") -> float:
    """``text`` as a finite number in ``[lo, hi]`` (``unit`` after the range in the message: ``" s"``); a
    ScenarioError naming ``flag`` otherwise."""
    from pneu_sim.base.errors import ScenarioError

    try:
        value = float(str(text))
    except ValueError:
        raise ScenarioError(flag, f"not a number: {text!r}") from None
    if not lo <= value <= hi:  # a NaN fails too
        raise ScenarioError(flag, f"must be in [{lo:g}, {hi:g}]{unit}, got {value!r}")
    return value
