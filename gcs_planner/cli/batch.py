"""``gcs-planner batch``: plan many jobs on a process pool or a Dask cluster."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import click

from gcs_planner.cli.energy_options import energy_options
from gcs_planner.errors import PlanFailure, PlanningError
from gcs_planner.outdir import OutputError
from gcs_planner.wording import count


@click.command()
@click.argument("batch_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(file_okay=False, path_type=Path),
              help="Output folder (default: the batch file's 'output:', relative to the current "
                   "folder, else ./BATCH_FILE_STEM).")
@click.option("--workers", type=click.IntRange(1, 256), default=1, show_default=True,
              help="Local worker processes.")
@click.option("--scheduler", metavar="tcp://HOST:8786", callback=lambda _c, _p, v: _scheduler(v),
              help="Run on an existing Dask cluster (dask.distributed scheduler address).")
@click.option("--dask-local", type=click.IntRange(1, 256), metavar="N",
              help="Start a Dask LocalCluster of N workers on 127.0.0.1.")
@click.option("--force", is_flag=True,
              help="Redo jobs whose outputs are already complete, and write into a non-empty "
                   "folder that is not a gcs-planner output (only our files are written).")
@click.option("--fly-sim", is_flag=True,
              help="Also fly each job's mission on the built-in simulated vehicle.")
@click.option("--no-report", is_flag=True, help="Do not write each job's report.html.")
@click.option("--no-progress", is_flag=True, help="No progress bar.")
@energy_options
def batch(batch_file: Path, output: Path | None, workers: int, scheduler: str | None,
          dask_local: int | None, force: bool, fly_sim: bool, no_report: bool,
          no_progress: bool, vehicle: Path | None = None, wind=None) -> None:
    """Plan every job of BATCH_FILE; write each job's mission files and summaries."""
    from gcs_planner.batch import load_batch, run_batch
    from gcs_planner.batch.executors import ExecutorChoice
    from gcs_planner.batch.run import check_batch_folder
    from gcs_planner.batch.spec import check_sites, with_overrides
    from gcs_planner.batch.summary import totals, write_summaries

    if scheduler and dask_local:
        raise click.UsageError("give --scheduler or --dask-local, not both")
    from gcs_planner.config.profile import read_profile

    flags = {**({"fly_sim": True} if fly_sim else {}), **({"report": False} if no_report else {}),
             **({"vehicle": read_profile(vehicle)} if vehicle else {}), **({"wind": wind} if wind else {})}
    spec = with_overrides(load_batch(batch_file), **flags)
    out, why = output_folder(output, spec.output, batch_file)
    check_batch_folder(out, spec, force=force)  # before the sites: the cheaper refusal first
    check_sites(spec)  # bad input is exit 2 with nothing written, not failed jobs (exit 3)
    choice = ExecutorChoice(workers=workers, scheduler=scheduler, dask_local=dask_local)
    bar: _Progress | None = None

    def start() -> None:  # once the executor answers: an error before it stays one line
        nonlocal bar
        click.echo(f"batch: {count(len(spec.jobs), 'job')} on {choice.label} -> {out} ({why})", err=True)
        bar = _Progress(len(spec.jobs), enabled=not no_progress)

    def update(result, done: int, total: int) -> None:
        if bar is not None:
            bar.update(result, done, total)

    def stages(running: dict[str, str]) -> None:
        if bar is not None:
            bar.stages(running)

    try:
        results = run_batch(spec, out, choice, force=force, on_result=update, on_stages=stages,
                            on_start=start)
    except KeyboardInterrupt as exc:
        if bar is not None:
            bar.close()
        click.echo("batch: interrupted; finished jobs are complete, the others were not written",
                   err=True)
        sys.exit(128 + getattr(exc, "signum", 2))  # 130 for Ctrl-C, 143 for SIGTERM
    if bar is not None:
        bar.close()
    try:
        write_summaries(out, results, title=f"gcs-planner batch: {batch_file.name}", executor=choice.label)
    except OSError as exc:  # a full or read-only disk: the job folders written are whole
        raise OutputError(f"{out}: cannot write {Path(exc.filename or 'the summaries').name}: "
                          f"{exc.strerror or exc}") from None
    t = totals(results)
    click.echo(f"batch: {t['ok']} planned, {t['skipped']} skipped (complete), {t['failed']} failed; "
               f"summary in {out / 'summary.csv'}, {out / 'index.html'}")
    for r in results:
        if r.status == "failed":
            click.echo(f"  failed: {r.name}: {r.error}", err=True)
    if t["failed"]:
        raise PlanningError(f"{t['failed']} of {t['jobs']} jobs failed (see {out / 'summary.csv'})",
                            PlanFailure.JOBS_FAILED)


_SCHEME = re.compile(r"^(tcp|tls|ws|wss)://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9._-]+):(\d{1,5})$")


def _scheduler(value: str | None) -> str | None:
    """``--scheduler``: a dask.distributed address, checked before any connection is tried
    ('not a url' ended in a 70-line ValueError traceback)."""
    if value is None:
        return None
    match = _SCHEME.match(value.strip())
    if match is None or not 1 <= int(match.group(3)) <= 65535:
        raise click.BadParameter(f"expected a Dask scheduler address tcp://HOST:PORT (or tls://, "
                                 f"ws://, wss://; port 1-65535), got {value!r}")
    return value.strip()


def output_folder(option: Path | None, from_file: str | None, batch_file: Path) -> tuple[Path, str]:
    """Where the batch writes, and why there: -o, else the file's ``output:`` (relative to
    the current folder), else ``./<batch file stem>``."""
    if option is not None:
        return option, "-o"
    if from_file:
        return Path(from_file), f"'output:' of {batch_file.name}"
    return Path(batch_file.stem), "default: the batch file's name in the current folder"


class _Progress:
    """A tqdm bar that shows jobs done, failed and the ETA."""

    def __init__(self, total: int, enabled: bool) -> None:
        from gcs_planner.progress import progress_bar

        self.failed = 0
        self.bar = progress_bar(total=total, unit="job", disable=not enabled, file=sys.stderr,
                                dynamic_ncols=True)

    def update(self, result, done: int, total: int) -> None:
        self.failed += result.status == "failed"
        self.bar.set_postfix(failed=self.failed, last=result.name, refresh=False)
        self.bar.update(1)

    def stages(self, running: dict[str, str]) -> None:
        """Show what the running jobs are doing (the bar moves only when a job ends)."""
        now = "; ".join(f"{name}: {what}" for name, what in running.items())
        # in a log the next timed line shows it: a forced redraw per stage is a line each
        self.bar.set_description_str(now[:90], refresh=self.bar.terminal)

    def close(self) -> None:
        self.bar.close()
