"""The ``anisonav`` command group: the console script and the ``rio anisonav`` plugin.

Errors are handled in one place (:func:`handle_errors`, applied to every command by the group):

* :class:`~anisonav.errors.AnisonavError` → ``Error: <message>`` on stderr and its exit code
  (2 bad input, 3 unreachable goal, 4 negative loop);
* click's own usage errors → exit 2 (click's convention);
* SIGINT, SIGTERM, SIGHUP → ``anisonav: interrupted (SIGTERM)``, no temporary file left, and
  exit 130, 143, 129 (:mod:`anisonav.interrupts`);
* anything else → ``Error: <type>: <message>`` and exit 1; ``-v`` prints the traceback too.
"""
from __future__ import annotations

import functools
import logging
import os
import sys
import traceback

import click

from ..errors import AnisonavError
from .options import verbosity


class CommandError(click.ClickException):
    """A click exception carrying anisonav's exit code and a one-line-per-problem message."""

    def __init__(self, message: str, exit_code: int = 1):
        super().__init__(message)
        self.exit_code = exit_code


def handle_errors(func):
    """Turn anisonav's and unexpected exceptions into a clear ``Error:`` line and an exit code."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        from ..interrupts import Interrupted, interrupts_raised

        try:
            with interrupts_raised():
                return func(*args, **kwargs)
        except (click.exceptions.Exit, click.Abort, click.ClickException):
            raise
        except KeyboardInterrupt as err:  # Interrupted, or a Ctrl-C before the handlers
            from ..io.atomic import remove_temporaries

            remove_temporaries()
            signal_ = err if isinstance(err, Interrupted) else Interrupted()
            click.echo(f"anisonav: interrupted ({signal_.name})", err=True)
            raise click.exceptions.Exit(signal_.exit_code) from None
        except AnisonavError as err:
            if verbosity() > 1:
                traceback.print_exc(file=sys.stderr)
            message = str(err) or type(err).__name__
            if getattr(err, "problems", None):  # a legend: one line per problem
                message = "\n".join(err.problems)
            raise CommandError(message, err.exit_code) from None
        except BrokenPipeError:  # `anisonav plan ... | head`: exit 1, as Python tools do
            from ..io.atomic import remove_temporaries

            remove_temporaries()
            try:  # nothing more to flush into the closed pipe at exit
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())
            except (OSError, ValueError, AttributeError):
                pass
            raise click.exceptions.Exit(1) from None
        except MemoryError:
            raise CommandError("out of memory (try a smaller raster or --neighbourhood)", 1) from None
        except Exception as err:  # noqa: BLE001 - the one place that catches everything
            if verbosity() > 0:
                traceback.print_exc(file=sys.stderr)
                hint = ""
            else:
                hint = " (run with -v for the traceback)"
            detail = str(err).splitlines()[0] if str(err) else ""
            message = f"unexpected {type(err).__name__}" + (f": {detail}" if detail else "") + hint
            raise CommandError(message, 1) from None

    return wrapper


class OneLineUsageError(click.UsageError):
    """A usage error shown as the one ``Error:`` line every other error is (exit 2), with where
    to find the usage: ``Error: No such option: --bogus (see 'anisonav plan --help')``."""

    def __init__(self, err: click.UsageError):
        super().__init__(err.format_message(), err.ctx)
        self.exit_code = err.exit_code

    def show(self, file=None) -> None:
        ctx = self.ctx
        where = ""
        if ctx is not None:
            names = ctx.help_option_names or ["--help"]
            help_option = max(names, key=len)
            where = f" (see '{ctx.command_path} {help_option}')"
        message = " ".join(self.format_message().split()).rstrip(".")
        click.echo(f"Error: {message}{where}", err=True)


def _one_line(err: click.UsageError) -> click.UsageError:
    return err if isinstance(err, OneLineUsageError) else OneLineUsageError(err)


class AnisonavGroup(click.Group):
    """A group whose commands all run under :func:`handle_errors`, imported when first used.

    A command's module is imported only when the command runs (or help lists it), so
    ``anisonav plan`` does not load what ``check`` or ``batch`` need.
    """

    #: name → (module under anisonav.cli, attribute)
    LAZY = {"plan": ("plan", "plan"), "check": ("check", "check"),
            "compile": ("compile", "compile_cmd"), "compare": ("compare", "compare"),
            "batch": ("batch", "batch")}

    def list_commands(self, ctx):
        names = set(super().list_commands(ctx)) | {n for n in self.LAZY if _available(n)}
        return sorted(names)

    def get_command(self, ctx, name):
        if name not in self.commands and name in self.LAZY and _available(name):
            module, attr = self.LAZY[name]
            import importlib

            self.add_command(getattr(importlib.import_module(f"{__package__}.{module}"), attr))
        return super().get_command(ctx, name)

    def make_context(self, info_name, args, parent=None, **extra):
        try:
            return super().make_context(info_name, args, parent=parent, **extra)
        except click.UsageError as err:  # the group's own options: `anisonav --bogus`
            raise _one_line(err) from None

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except click.UsageError as err:  # a command's options and arguments
            raise _one_line(err) from None

    def add_command(self, cmd, name=None):
        if cmd.callback is not None and not getattr(cmd.callback, "_anisonav_handled", False):
            cmd.callback = handle_errors(cmd.callback)
            cmd.callback._anisonav_handled = True
        super().add_command(cmd, name)


def _available(name: str) -> bool:
    """``batch`` needs the batch extra's modules; every other command is always there."""
    if name != "batch":
        return True
    import importlib.util

    return importlib.util.find_spec(f"{__package__}.batch") is not None


def _configure_logging(level: int) -> None:
    py_level = logging.WARNING if level == 0 else logging.INFO if level == 1 else \
        logging.DEBUG if level > 1 else logging.ERROR
    logger = logging.getLogger("anisonav")
    logger.setLevel(py_level)
    if not logger.handlers:
        handler = logging.StreamHandler()
        handler.setFormatter(logging.Formatter("anisonav: %(message)s"))
        logger.addHandler(handler)
    # GDAL chatter through rasterio only when asked for (-vv).
    logging.getLogger("rasterio").setLevel(logging.DEBUG if level > 1 else logging.CRITICAL)


@click.group(cls=AnisonavGroup, name="anisonav", context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--verbose", "-v", count=True, help="More messages; -v shows tracebacks of bugs.")
@click.option("--quiet", "-q", count=True, help="Fewer messages (no progress).")
@click.version_option(None, "--version", "-V", package_name="anisonav", prog_name="anisonav")
@click.pass_context
def cli(ctx, verbose, quiet):
    """Least-cost paths over label rasters whose ground units have direction-dependent costs.

    \b
    Exit codes: 0 success, 2 bad input or usage, 3 a goal is unreachable,
    4 the map holds a negative-cost loop (no least-cost path), 1 anything else.
    """
    parent = ctx.obj if isinstance(ctx.obj, dict) else {}
    level = int(parent.get("verbosity", 0)) + verbose - quiet
    ctx.obj = {**parent, "verbosity": level}
    _configure_logging(level)


def main(argv=None):  # pragma: no cover - convenience for `python -m anisonav.cli.main`
    return cli.main(args=argv, prog_name="anisonav")


if __name__ == "__main__":  # pragma: no cover
    main()
