"""Batches: many scenes rendered by one command, here, in local processes or on Dask.

Imports and start-up are paid once per worker, not once per scene; each scene is the
same `render_to_file` as a single render (so the same bytes), and one scene's failure
is its own line in the summary while the others go on. The back ends are compare's
(`cg4render.tools.compare.execute`): in this process, `-j N` spawned processes, or a
Dask distributed scheduler.
"""

from __future__ import annotations

import os
import string
import time
from dataclasses import dataclass, replace

from cg4render.errors import UserError

# the fields of an output template, e.g. -o 'out/{stem}-{hsr}-{shade}.png'
TEMPLATE_FIELDS = ("stem", "hsr", "shade")
DEFAULT_EXTENSION = ".png"    # of the files in a -o DIR/ batch


@dataclass(frozen=True)
class BatchJob:
    """One scene of a batch: render `scene` to `output` with `options` (RenderOptions)."""

    scene: str
    output: str
    options: object

    @property
    def key(self) -> str:
        return self.scene


def is_folder_target(output: str) -> bool:
    """-o DIR/ (a trailing separator): one {stem}.png per scene inside DIR (made if missing)."""
    return output.endswith(("/", os.sep))


def output_paths(scenes, output: str, hsr: str, shade: str) -> list:
    """The output file of each scene: `output` as a template, or a folder of stems.

    Fields: {stem} (the scene's file name without its extension), {hsr}, {shade}.
    UserError for an unknown field, or where two scenes would write the same file.
    """
    if is_folder_target(output):
        output = os.path.join(output, "{stem}" + DEFAULT_EXTENSION)
    check_template(output)
    paths = [output.format(stem=os.path.splitext(os.path.basename(s))[0], hsr=hsr, shade=shade)
             for s in scenes]
    first = {}
    for i, (scene, path) in enumerate(zip(scenes, paths)):
        other = first.setdefault(os.path.abspath(path), i)
        if other != i:
            raise UserError(f"{scenes[other]} and {scene} would both be written to {path} "
                            "(put {stem} in the output template, or give a folder: -o DIR/)",
                            output)
    return paths


def check_template(output: str) -> None:
    """UserError unless every field of `output` is a bare {stem}, {hsr} or {shade}.

    A conversion (`{stem!r}`) or format spec (`{stem:>9999999999}`, which would build a
    10 GB name) is refused like an unknown field; an unpaired brace is refused by name.
    """
    try:
        parsed = list(string.Formatter().parse(output))
    except ValueError as exc:
        raise UserError(f"bad output template: {exc} (write a literal brace as {{{{ or }}}})",
                        output) from None
    for _, name, spec, conversion in parsed:
        if name is None:
            continue
        if name not in TEMPLATE_FIELDS or spec or conversion:
            field = name + (f"!{conversion}" if conversion else "") + (f":{spec}" if spec else "")
            raise UserError(f"unknown field {{{field}}} in the output template "
                            f"(use {', '.join('{' + f + '}' for f in TEMPLATE_FIELDS)})", output)


def plan(scenes, output: str, options) -> list:
    """The BatchJobs of `scenes` (paths) rendered with `options` to `output` (a template);
    a -o DIR/ folder is made only once the template is known to be good."""
    paths = output_paths(scenes, output, options.hsr, options.shade)
    if is_folder_target(output) and not os.path.isdir(output):
        try:
            os.makedirs(output, exist_ok=True)
        except OSError as exc:
            raise UserError(f"cannot create the output folder: {exc.strerror}", output) from None
    return [BatchJob(scene, path, replace(options)) for scene, path in zip(scenes, paths)]


def run_batch_job(job: BatchJob) -> dict:
    """Render one scene of a batch; never raises: a failure is status 'failed' and its line.

    Returns {"key", "status", "output", "seconds"} and, when ok, "width" and "height",
    or "error": one line, "file:line: message" for a user error.
    """
    from cg4render.render import render_to_file

    t0 = time.perf_counter()
    try:
        result = render_to_file(job.scene, job.output, replace(job.options))
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001  (one scene must not stop the others)
        message = str(exc) if isinstance(exc, UserError) else \
            f"{job.scene}: internal error: {type(exc).__name__}: {exc}"
        return {"key": job.key, "status": "failed", "output": job.output,
                "seconds": time.perf_counter() - t0, "error": " ".join(message.split())}
    return {"key": job.key, "status": "ok", "output": job.output,
            "seconds": time.perf_counter() - t0, "width": result.width,
            "height": result.height}


def run_batch(jobs, processes: int = 1, scheduler: str | None = None, progress=None,
              on_result=None) -> list:
    """Run every job (in this process, `processes` local processes, or on a Dask
    scheduler); the results in the order of `jobs`. on_result(job, result) is called as
    each arrives (errors can be shown at once)."""
    from cg4render.tools.compare import execute

    results = {}

    def arrived(job, res):
        results[job.key] = res
        if on_result is not None:
            on_result(job, res)

    execute(jobs, n_procs=processes, scheduler=scheduler, progress=progress,
            on_result=arrived, run=run_batch_job)
    return [results[job.key] for job in jobs]


def exit_code(results) -> int:
    """0 if every scene was rendered, 1 if some failed, 2 if none could be rendered."""
    failed = sum(r["status"] != "ok" for r in results)
    if failed == 0:
        return 0
    return 2 if failed == len(results) else 1


def summary(results, seconds: float) -> str:
    """One line: how many scenes were rendered, how many failed, in how long."""
    ok = sum(r["status"] == "ok" for r in results)
    failed = len(results) - ok
    text = f"rendered {ok} of {len(results)} scenes in {seconds:.2f} s"
    return text + (f" ({failed} failed)" if failed else "")
