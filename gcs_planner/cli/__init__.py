"""The ``gcs-planner`` command: a thin click layer over the library.

Each sub-command lives in its own module under :mod:`gcs_planner.cli` and is imported
only when used, so ``gcs-planner validate`` does not pay for pymavlink or matplotlib.
Library errors become one line on stderr and the error class's exit code.
"""

from __future__ import annotations

import contextlib
import importlib
import signal
import sys

import click

from gcs_planner import __version__
from gcs_planner.errors import EXIT_CODES, GcsPlannerError, exit_code_table
from gcs_planner.cli.choices import Number
from gcs_planner.input_file import MAX_INPUT_MB
from gcs_planner.escape import terminal

#: what every sub-command's --help ends with
COMMAND_EPILOG = ("Exit codes: " + ", ".join(f"{c} {short}" for c, short, _ in EXIT_CODES)
                  + " (gcs-planner --help explains them).")

#: command name -> "module:function" (module relative to gcs_planner.cli)
COMMANDS: dict[str, str] = {
    "validate": "site:validate",
    "towers": "towers:towers",
    "scene": "scene:scene",
    "path": "path:path",
    "plan": "plan:plan",
    "sim": "sim:sim",
    "fly": "fly:fly",
    "upload": "transfer:upload",
    "download": "transfer:download",
    "clear": "transfer:clear",
    "track": "fly:track",
    "batch": "batch:batch",
    "report": "report:report",
    "import": "ledger:import_ledger",
    "calibrate": "calibrate:calibrate",
    "fleet": "fleet:fleet",
}


class RunInterrupted(GcsPlannerError):
    """The run was stopped by a signal; exit 128 + its number (130 for Ctrl-C)."""

    def __init__(self, signum: int) -> None:
        import signal

        super().__init__(f"interrupted by {signal.Signals(signum).name}; "
                         "output folders are the previous ones or the new ones, whole")
        self.exit_code = 128 + signum


class LazyGroup(click.Group):
    """A group whose sub-commands are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(name for name in COMMANDS if self._load(name) is not None)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        return self._load(cmd_name)

    def invoke(self, ctx: click.Context):  # noqa: ANN201 - click's signature
        """Run the command; an interrupt (Ctrl-C, SIGTERM, SIGHUP) becomes one line."""
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt as exc:
            raise RunInterrupted(getattr(exc, "signum", 2)) from None

    @staticmethod
    def _load(name: str) -> click.Command | None:
        target = COMMANDS.get(name)
        if target is None:
            return None
        module_name, attr = target.split(":")
        full = f"gcs_planner.cli.{module_name}"
        try:
            module = importlib.import_module(full)
        except ModuleNotFoundError as exc:
            if exc.name == full:  # the command's module is not written yet
                return None
            raise
        command = getattr(module, attr)
        if not command.epilog:
            command.epilog = COMMAND_EPILOG
        return command


@click.group(cls=LazyGroup, epilog="\b\nExit codes (every command):\n" + exit_code_table())
@click.version_option(__version__, prog_name="gcs-planner")
@click.option("--max-input-mb", type=Number(min=0.001, max=MAX_INPUT_MB), default=None,
              help="Refuse input files larger than this (default 20 MB, or $GCS_PLANNER_MAX_INPUT_MB).")
@click.option("--max-towers", type=click.IntRange(min=1), default=None,
              help="Refuse sites with more towers than this (default 500, about 3 s of planning "
                   "each; or $GCS_PLANNER_MAX_TOWERS).")
def cli(max_input_mb: float | None, max_towers: int | None) -> None:
    """Plan, upload and fly UAV inspection missions around transmission towers."""
    from gcs_planner.input_file import set_max_input_mb

    set_max_input_mb(max_input_mb)
    # importing tower_limit imports the whole config package (the site loader, the scene,
    # scipy: about 1 s of CPU); a command that reads no site (``sim``, ``fly``, ``upload``)
    # need not pay it. Not yet imported, the limit is at its default already; imported (an
    # earlier command of this process), it is set or reset here, as before.
    if max_towers is not None or "gcs_planner.config.tower_limit" in sys.modules:
        from gcs_planner.config.tower_limit import set_max_towers

        set_max_towers(max_towers)


def main(argv: list[str] | None = None) -> None:
    """Console entry point: run the CLI, turning library errors into exit codes.

    A signal at any moment ends in one line and 128 + its number: inside the command
    (LazyGroup.invoke), while an error is being printed, or after the command is done
    (the output is then published whole: a SIGTERM there used to end the process
    without a word, 3 of 17 times).
    """
    from gcs_planner import interrupts

    interrupts.install()
    if not sys.warnoptions:  # numpy / library warnings are not ours to print before our line
        import warnings

        warnings.simplefilter("ignore")
    try:
        code = _dispatch(argv)
    except KeyboardInterrupt as exc:
        code = _say_interrupted(getattr(exc, "signum", signal.SIGINT))
    sys.exit(_finish(code))


def _say_interrupted(signum: int) -> int:
    exc = RunInterrupted(signum)
    with contextlib.suppress(KeyboardInterrupt):
        click.echo(str(exc), err=True)
    return exc.exit_code


def _finish(code: int | str | None) -> int | str | None:
    """Hold the signals, and report one that came while we were ending (it is consumed)."""
    from gcs_planner import interrupts

    signum = None
    with interrupts.held(reraise=False) as hold:
        try:
            pending = signal.sigpending() & {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
            if pending:  # blocked in this thread, not yet delivered
                signum = signal.sigwait(pending)
        except (AttributeError, ValueError, OSError):
            pass
    signum = signum or hold.signum  # or delivered to another thread and deferred
    if signum and not (isinstance(code, int) and code >= 128):  # not said yet
        code = _say_interrupted(signum)
    return code


def _dispatch(argv: list[str] | None) -> int | str | None:
    """Run the command; the exit code (errors printed in one line)."""
    try:
        cli.main(args=argv, prog_name="gcs-planner", standalone_mode=False)
    except SystemExit as exc:  # a command's own sys.exit (batch's interrupted line)
        return exc.code
    except RunInterrupted as exc:
        click.echo(str(exc), err=True)
        return exc.exit_code
    except GcsPlannerError as exc:  # names the user's files and ids: escaped, one line
        click.echo(f"error: {terminal(exc)}", err=True)
        return exc.exit_code
    except MemoryError:  # input the validators let through still must not end in a traceback
        click.echo("error: out of memory: the input asks for more work than this machine holds "
                   "(shrink the bounds, the standoff or the number of towers)", err=True)
        return 1
    except click.exceptions.Abort:
        click.echo("aborted", err=True)
        return 130
    except click.UsageError as exc:  # one line like every other error, and where to look
        where = exc.ctx.command_path if exc.ctx is not None else "gcs-planner"
        click.echo(f"error: {where}: {terminal(exc.format_message())} (see {where} --help)", err=True)
        return exc.exit_code
    except click.ClickException as exc:
        exc.show()
        return exc.exit_code
    except click.exceptions.Exit as exc:
        return exc.exit_code
    return 0
