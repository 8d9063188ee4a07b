"""The ``cdt`` command: one module per subcommand, each a thin call into the library.

Every subcommand is a typer command on one click group; its parameters are declared once in
cdt_cli.cli.params and named by type in its signature. Only the subcommand being run is
imported, so answering a goal loads no OpenCV or shapely.
"""

from __future__ import annotations

import contextlib
import errno
import importlib
import os
import sys
from typing import Annotated

import typer

from cdt_cli.errors import CdtError, shown

#: subcommand -> (module in cdt_cli.cli, function, its line in ``cdt --help``), in the order
#: ``cdt --help`` lists them (the line is short enough not to be cut there)
COMMANDS = {
    "build-map": ("build_map", "build_map", "Build a map's convex dissection, once per map."),
    "set-init": ("set_init", "set_init", "SetInit: the encoding sets of one or more starts."),
    "info": ("info", "info", "Describe a .cdtmap or .cdtinit file."),
    "get-goal": ("get_goal", "get_goal", "Optimal paths to goals from a SetInit (GetGoal)."),
    "path": ("path", "path", "Optimal paths from a start, without a SetInit."),
    "pairs": ("pairs", "pairs", "Optimal paths for many (start, goal) pairs."),
    "export": ("export", "export", "The free space, cells and cutlines as GeoJSON."),
    "render": ("render", "render", "Draw the map, its cells, cutlines and paths (PNG)."),
    "distance-field": (
        "distance_field",
        "distance_field",
        "The exact distance from the start at every pixel.",
    ),
    "plan": ("plan", "plan", "build-map, set-init and get-goal in one, cached."),
}
GROUPS = {"cache": ("cache", "app")}

HELP = """Globally optimal 2D paths from one start to every point (CDT-Dijkstra).

build-map once per map, set-init once per start, then get-goal for any number of goals."""


def _show_version(value: bool) -> None:
    if value:
        from cdt_cli.version import version

        print(f"cdt {version()}")
        raise typer.Exit()


def build_app(only: str | None = None):
    """The click group of the subcommands; with ``only``, that subcommand alone is imported
    (so that answering a goal loads nothing the other commands need), and help and errors
    still name it ``cdt ONLY``."""
    app = typer.Typer(
        name="cdt",
        help=HELP,
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
        context_settings={"help_option_names": ["-h", "--help"]},
    )

    @app.callback()
    def top(
        version: Annotated[
            bool,
            typer.Option(
                "--version",
                callback=_show_version,
                is_eager=True,
                show_default=False,
                help="Print the version and exit.",
            ),
        ] = False,
        debug: Annotated[
            bool,
            typer.Option(
                "--debug",
                show_default=False,
                help="Show the traceback of an internal error (also CDT_DEBUG=1; anywhere on "
                "the line).",
            ),
        ] = False,
    ) -> None:
        del version, debug  # --version acts in its callback; main() reads --debug itself

    for name, (module, func, short) in COMMANDS.items():
        if only is None or only == name:
            command = getattr(importlib.import_module(f"cdt_cli.cli.{module}"), func)
            app.command(name, short_help=short)(command)
    for name, (module, attr) in GROUPS.items():
        if only is None or only == name:
            group = getattr(importlib.import_module(f"cdt_cli.cli.{module}"), attr)()
            app.add_typer(group, name=name)
    return typer.main.get_command(app)


def main() -> None:
    """Entry point: bad input is one line on stderr and exit code 2, never a traceback.

    An OSError (a file that cannot be read or written, a full disk, closed output) is the
    environment, not a bug: exit 2 naming the file. Exit 1 is for internal errors only, and
    their traceback is shown with ``--debug`` (or ``CDT_DEBUG=1``).
    """
    args = sys.argv[1:]
    debug = "--debug" in args or bool(os.environ.get("CDT_DEBUG"))
    args = [a for a in args if a != "--debug"]
    if not debug:
        import warnings

        warnings.simplefilter("ignore", RuntimeWarning)  # numpy noise on extreme inputs
    try:
        if sys.stdout is None:
            raise CdtError("standard output is closed")
        _run(args)
        sys.stdout.flush()  # a full disk or closed pipe shows here, not at interpreter exit
    except CdtError as e:
        _fail(f"cdt: error: {e}", 2)
    except KeyboardInterrupt:
        _fail("cdt: interrupted", 130)
    except BrokenPipeError:
        _quiet_stdout()
        sys.exit(0)
    except OSError as e:
        if debug:
            raise
        _fail(f"cdt: error: {_os_error_text(e)}", 2)
    except MemoryError:
        if debug:
            raise
        _fail("cdt: error: out of memory (the input needs more than this machine allows)", 2)
    except Exception as e:  # an internal error: still one line, exit 1
        if debug:
            raise
        _fail(
            f"cdt: internal error: {type(e).__name__}: {shown(e, 300)} (run with --debug "
            "for details)",
            1,
        )


def _run(args: list[str]) -> None:
    """Parse and run; a usage error prints the usage line, then one ``cdt: error:`` line, and
    exits 2, like every other bad input."""
    import click
    from click.exceptions import NoArgsIsHelpError

    known = args[0] if args and (args[0] in COMMANDS or args[0] in GROUPS) else None
    group = build_app(known)
    code = 0
    try:  # click's own main() would turn a broken pipe into exit 1: main() handles it
        with group.make_context("cdt", list(args)) as ctx:
            group.invoke(ctx)
    except typer.Exit as e:  # --help, --version
        code = e.exit_code
    except NoArgsIsHelpError as e:  # "cdt" or "cdt cache" alone: the help
        print(e.ctx.get_help() if e.ctx is not None else e.format_message())
        return
    except click.UsageError as e:
        ctx = e.ctx if e.ctx is not None else _context_of(group, known)
        print(ctx.get_usage(), file=sys.stderr)
        _fail(f"cdt: error: {_one_line(e.format_message())} (see {ctx.command_path} --help)", 2)
    except click.ClickException as e:
        _fail(f"cdt: error: {_one_line(e.format_message())}", 2)
    if isinstance(code, int) and code:
        sys.exit(code)


def _context_of(group, name: str | None):
    """The context of ``cdt NAME`` (or of ``cdt``), for a usage error the parser raised without
    one (``--goal 8``: an option given too few values), so that it too shows the usage line."""
    top = group.make_context("cdt", [], resilient_parsing=True)
    command = group.get_command(top, name) if name is not None else None
    if command is None:
        return top
    return command.make_context(name, [], parent=top, resilient_parsing=True)


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _os_error_text(e: OSError) -> str:
    what = e.strerror or str(e)
    if e.filename is not None:
        return f"{shown(e.filename)}: {what}"
    if e.errno in (errno.ENOSPC, errno.EPIPE, errno.EBADF, errno.EIO):
        return f"cannot write the output: {what}"
    return what


def _fail(message: str, code: int) -> None:
    _quiet_stdout()
    with contextlib.suppress(Exception):
        print(message, file=sys.stderr, flush=True)
    sys.exit(code)


def _quiet_stdout() -> None:
    """Drop output that cannot be written any more, so that Python's own flush at exit does not
    print a second message (or change the exit code) for a full disk or a closed pipe."""
    with contextlib.suppress(Exception):
        sys.stdout.flush()
    with contextlib.suppress(Exception):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
