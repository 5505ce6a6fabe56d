"""The main job: execute every notebook headlessly and write the figures and the report.

Notebooks are executed as copies under ``build/`` (the committed ones, nbval's reference,
are never rewritten), with ``VBI_FIGURES_DIR`` (where :func:`vbi.teach.figures.save`
writes) and ``VBI_REPRODUCE=1`` (the full-resolution grids) set.
"""

from __future__ import annotations

import asyncio
import json
import os
import re
import shutil
import signal
import sys
import time
from pathlib import Path

from vbi.common import write_output


def reproduce(notebooks: str | Path = "notebooks", build: str | Path = "build",
              figures: str | Path = "figures", report: str | Path = "REPORT.md",
              timeout: int = 1800) -> int:
    """Execute every ``*.ipynb`` in ``notebooks``; return 0 if all ran, 1 otherwise."""
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    from vbi.common import SIGNALLED, check_folder, check_output, interruption
    from vbi.errors import VbiInputError

    notebooks, build, figures = Path(notebooks), Path(build), Path(figures)
    if not notebooks.is_dir():
        raise VbiInputError(f"--notebooks {notebooks}: no such folder; REPORT.md is left as it is")
    paths = sorted(notebooks.glob("*.ipynb"))
    if not paths:
        raise VbiInputError(f"--notebooks {notebooks}: no notebooks (*.ipynb) in it; "
                            f"REPORT.md is left as it is")
    target = check_output(report, "--report", inputs=paths)  # "-": standard output
    from vbi.teach.classroom import read_notebook

    sources = [read_notebook(path) for path in paths]  # every one a notebook, before work
    _check_folders(notebooks, build, figures)
    check_folder(build, "--build")
    check_folder(figures, "--figures")
    rows_file = (build / "report_rows.jsonl").resolve()
    rows_file.unlink(missing_ok=True)
    os.environ.update(VBI_FIGURES_DIR=str(figures.resolve()), VBI_REPRODUCE="1",
                      VBI_REPORT_ROWS=str(rows_file))
    os.environ.pop("MPLBACKEND", None)  # the kernel's inline backend, as under nbval

    from tqdm.auto import tqdm

    rows: list[tuple[str, str, float]] = []
    for path, nb in tqdm(list(zip(paths, sources, strict=True)), desc="notebooks", unit="nb"):
        copy = build / "notebooks" / path.name
        shutil.copyfile(path, copy)
        client = NotebookClient(nb, timeout=timeout, kernel_name="python3",
                                resources={"metadata": {"path": str(copy.parent)}})
        start = time.perf_counter()
        print(f"vbi reproduce: executing {path} ...", flush=True)
        ours = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:  # the kernel's own messages (and its traceback when it is stopped) to a log
            with open(build / "kernels.log", "a") as log:
                client.execute(stderr=log)
            status = "ok"
        except CellExecutionError as exc:
            plain = re.sub(r"\x1b\[[0-9;]*[A-Za-z]", "", str(exc))  # no terminal colours
            status = "FAILED: " + (plain.strip().splitlines() or [""])[-1][:200]
        except (asyncio.CancelledError, Exception) as exc:
            # nbclient takes Ctrl-C and SIGTERM while it runs (it stops the kernel), and
            # its event loop ends in its own errors: an interruption, not a failure
            if getattr(client, "_async_cleanup_kernel_future", None) and not SIGNALLED:
                SIGNALLED.append(signal.SIGINT)  # nbclient's handler took it: which is lost
            if SIGNALLED:
                raise interruption() from None
            if not isinstance(exc, DeadKernelError | CellTimeoutError):
                raise
            status = f"FAILED: {type(exc).__name__}: {str(exc).strip()[:200]}"
        finally:  # nbclient leaves SIGTERM at the default (killed, no line): ours again
            for sig, handler in ours.items():
                if handler is not None:
                    signal.signal(sig, handler)
        elapsed = time.perf_counter() - start
        nbformat.write(nb, copy)
        rows.append((path.name, status, elapsed))
        print(f"vbi reproduce: {path.name}: {status} ({elapsed:.1f} s)", flush=True)

    pngs = sorted(p.name for p in figures.glob("*.png"))
    findings = ([json.loads(line) for line in rows_file.read_text().splitlines() if line]
                if rows_file.exists() else [])
    _write_report(target, rows, pngs, figures, findings)
    print(f"vbi reproduce: {len(rows)} notebook(s), {len(pngs)} figure(s) in {figures}/, "
          f"report in {report}")
    return 0 if all(status == "ok" for _, status, _ in rows) else 1


def _check_folders(notebooks: Path, build: Path, figures: Path) -> None:
    """Make ``figures`` and ``build/notebooks``, or refuse (before any work) an option that
    names a file, or a build folder whose copies would replace the notebooks themselves."""
    from vbi.errors import VbiInputError

    copies = (build / "notebooks").resolve()
    if copies == notebooks.resolve():
        raise VbiInputError(f"--build {build}: the executed copies would go to {copies}, "
                            f"onto the notebooks themselves; give another folder")
    for option, folder in (("--figures", figures), ("--build", build), ("--build", copies)):
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise VbiInputError(f"{option} {folder}: cannot make this folder "
                                f"({exc.strerror})") from None


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _write_report(path: Path | None, rows, pngs, figures: Path, findings=()) -> None:
    lines = [
        "# Reproduction report", "",
        "Written by `make reproduce` (`python -m vbi reproduce`). Each notebook was executed",
        "headlessly as a copy under `build/notebooks/` with its full-resolution grids; its",
        f"figures are in `{figures}/`, the curves in `data/reproduced/`.", "",
    ]
    if findings:
        lines += ["## The paper's results against ours", "",
                  "| item | the paper | ours | verdict | why |", "|---|---|---|---|---|"]
        lines += [f"| {_cell(f['item'])} | {_cell(f['paper'])} | {_cell(f['ours'])} | "
                  f"{_cell(f['verdict'])} | {_cell(f['reason'])} |" for f in findings]
        lines += ["", "## Notebooks", ""]
    lines += ["| notebook | status | time (s) |", "|---|---|---|"]  # never empty: checked
    lines += [f"| {name} | {status} | {elapsed:.1f} |" for name, status, elapsed in rows]
    lines += ["", f"Figures ({len(pngs)}):", ""]
    lines += [f"- `{figures}/{name}`" for name in pngs] or ["- none yet"]
    text = "\n".join(lines) + "\n"
    if path is None:
        sys.stdout.write(text)
    else:  # a file whole or not at all; a device or a pipe written through
        write_output(path, lambda fh: fh.write(text))
