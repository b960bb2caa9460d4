"""Shared CLI helpers: error handling, progress bars and common options.

Nothing below ``cli`` knows about the terminal; long-running functions take a
``progress(done, total)`` callback, and :func:`progress_bar` makes one.
"""

from __future__ import annotations

import contextlib
import functools
import shlex
import sys
import warnings
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import typer
from typer.core import TyperCommand

from ..exceptions import ConfigurationError, KitewindError, KitewindWarning

F = TypeVar("F", bound=Callable[..., Any])


def check_choice(option: str, value: str | None, choices: tuple[str, ...]) -> None:
    """Raise :class:`ConfigurationError` (one line, exit 1) unless ``value`` is a choice.

    Options with fixed choices are typed ``str`` with the choices as metavar
    (``--setup ground|airborne|gps``), so a wrong value is an expected failure with exit 1
    like every other, not a click usage error (exit 2).
    """
    if value is not None and value not in choices:
        raise ConfigurationError(f"{option} must be one of {', '.join(choices)}, not {value!r}")


def fail(message: str) -> typer.Exit:
    """Print one line to stderr and return the ``Exit(1)`` to raise."""
    typer.echo(f"kitewind: error: {message}", err=True)
    return typer.Exit(code=1)


def _show_warning(message, category, filename, lineno, file=None, line=None):  # noqa: ANN001
    typer.echo(f"kitewind: warning: {message}", err=True)


def handle_errors(func: F) -> F:
    """Turn expected failures into one stderr line and exit code 1 (never a traceback).

    ``KitewindError`` (bad file, bad option), ``FileNotFoundError``, ``PermissionError``
    and ``IsADirectoryError`` are expected; anything else is a bug and propagates.
    ``KitewindWarning`` is printed as one ``warning:`` line.
    """

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        old = warnings.showwarning
        warnings.showwarning = _show_warning
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("always", KitewindWarning)
                warnings.showwarning = _show_warning
                return func(*args, **kwargs)
        except KitewindError as exc:
            raise fail(str(exc)) from None
        except (FileNotFoundError, PermissionError, IsADirectoryError) as exc:
            raise fail(f"{exc.strerror or exc}: {exc.filename}") from None
        finally:
            warnings.showwarning = old

    return wrapper  # type: ignore[return-value]


@contextlib.contextmanager
def progress_bar(label: str, *, enabled: bool = True) -> Iterator[Callable[[int, int], None]]:
    """A ``progress(done, total)`` callback drawing a bar on stderr.

    The bar is drawn only when stderr is a terminal and ``enabled``; otherwise the callback
    does nothing, so logs and CI output stay clean. A ``done`` below the last one starts a
    new run (a caller that estimates more than once): the bar is closed and a new one
    drawn. (A run of one chunk, whose first call is already
    ``done == total``, leaves the full bar as it is.)
    """
    if not enabled or not sys.stderr.isatty():
        yield lambda done, total: None
        return
    state: dict[str, Any] = {"bar": None, "done": 0}

    def update(done: int, total: int) -> None:
        if state["bar"] is not None and done < state["done"]:
            state["bar"].__exit__(None, None, None)
            state["bar"], state["done"] = None, 0
        if state["bar"] is None:
            state["bar"] = typer.progressbar(length=max(total, 1), label=label, file=sys.stderr)
            state["bar"].__enter__()
        state["bar"].update(max(done - state["done"], 0))
        state["done"] = done

    try:
        yield update
    finally:
        if state["bar"] is not None:
            state["bar"].__exit__(None, None, None)


class KitewindCommand(TyperCommand):
    """A command whose help reads like the README.

    Arguments with a ``metavar`` show it alone (``Usage: kitewind estimate [OPTIONS] LOG``,
    ``LOG  Flight log ...``), not typer's ``{log}`` and ``log <path>``; options keep their
    metavar or the choices (``--setup <ground|airborne|gps>``).
    """

    def collect_usage_pieces(self, ctx: Any) -> list[str]:
        pieces = [self.options_metavar] if self.options_metavar else []
        for param in self.get_params(ctx):
            if param.param_type_name != "argument":
                continue
            name = param.metavar or param.name.upper()
            pieces.append(name if param.required else f"[{name}]")
        return pieces

    def format_options(self, ctx: Any, formatter: Any) -> None:
        args, opts = [], []
        for param in self.get_params(ctx):
            record = param.get_help_record(ctx)
            if record is None:
                continue
            if param.param_type_name == "argument":
                if param.metavar:
                    record = (param.metavar, record[1])
                args.append(record)
            else:
                opts.append(record)
        if args:
            with formatter.section("Arguments"):
                formatter.write_dl(args)
        if opts:
            with formatter.section("Options"):
                formatter.write_dl(opts)


def command_line(ctx: typer.Context, command: str) -> str:
    """``kitewind COMMAND ...`` as typed, rebuilt from the parameters given on the command
    line (for the provenance of reports): arguments as given, a flag for a boolean, a
    repeated option once per value."""
    parts = ["kitewind", command]
    for param in ctx.command.params:
        source = ctx.get_parameter_source(param.name)
        if getattr(source, "name", None) != "COMMANDLINE":
            continue
        value = ctx.params[param.name]
        if param.param_type_name == "argument":
            parts += [str(v) for v in value] if isinstance(value, (list, tuple)) else [str(value)]
        elif isinstance(value, bool):
            parts.append(param.opts[0] if value else (param.secondary_opts or ["?"])[0])
        else:
            flag = max(param.opts, key=len)
            for v in value if isinstance(value, (list, tuple)) else [value]:
                parts += [flag, str(v)]
    return " ".join(shlex.quote(p) for p in parts)


def parse_heights(text: str | None, option: str = "--heights") -> tuple[float, ...] | None:
    """Heights in metres from ``"60,100,150"`` (``;`` also separates); ``None`` for ``None``.

    Raises
    ------
    ConfigurationError
        Unless every item is a positive number (one line naming ``option``).
    """
    if text is None:
        return None
    try:
        values = tuple(float(v) for v in text.replace(";", ",").split(",") if v.strip())
    except ValueError:
        values = ()
    if not values or min(values) <= 0:
        raise ConfigurationError(f"{option} must be comma-separated positive heights in "
                                 f"metres (e.g. 60,100,150), not {text!r}")
    return values
