"""The app server as ``make app`` starts it (its recipe, read with ``make -n``, and
notebooks/voila.json): a burst of page loads never holds more kernels than the cap, a page
over the cap is HTTP 503 at once, kernels no page is connected to are culled (an open
page's is kept), a token keeps out whoever does not have it; and ``make lab`` passes
--allow-root as root."""

import asyncio
import os
import re
import shlex
import shutil
import subprocess
import time
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import browser as B  # tests/browser.py: servers started and stopped by PID
import pytest

pytest.importorskip("voila")
if not shutil.which("make"):
    pytest.skip("make is not installed", allow_module_level=True)

from vbi.teach.server import BUSY  # noqa: E402

CAP, IDLE, TOKEN = 3, 3, "classroom-word"


def make_n(target: str, **variables: str) -> list[str]:
    """The commands ``make <target>`` would run (nothing is run), whatever an outer make
    (``make test LAB_ARGS=...``) passes down in MAKEFLAGS."""
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    done = subprocess.run(["make", "-n", target, *(f"{k}={v}" for k, v in variables.items())],
                          cwd=B.ROOT, capture_output=True, text=True, check=True, env=env)
    return done.stdout.splitlines()


def _kernels(pid: int) -> int:
    """The kernels the server runs: its own children running ipykernel (a kernel's forks,
    which carry its command line for a moment, are not kernels)."""
    count = 0
    for child in B._children(pid):
        try:
            stat = Path(f"/proc/{child}/stat").read_text()
            mine = int(stat.rsplit(")", 1)[1].split()[1]) == pid
            count += mine and b"ipykernel" in Path(f"/proc/{child}/cmdline").read_bytes()
        except OSError:
            pass
    return count


@pytest.fixture
def app_server(tmp_path):
    """make app's own command line, on a copy of notebooks/voila.json next to a one-cell
    notebook, with VOILA_ARGS giving a free port, a token, the cap and a short idle time."""
    import nbformat

    folder = tmp_path / "notebooks"
    folder.mkdir()
    shutil.copy(B.ROOT / "notebooks" / "voila.json", folder)
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("print(1 + 1)")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3"}
    nbformat.write(nb, folder / "tiny.ipynb")
    port = B.free_port()
    args = (f"--port={port} --Voila.ip=127.0.0.1 --token={TOKEN} "
            f"--CappedKernelManager.max_kernels={CAP} "
            f"--MappingKernelManager.cull_idle_timeout={IDLE} "
            "--MappingKernelManager.cull_interval=1")
    line = next(x for x in make_n("app", VOILA_ARGS=args) if "voila --no-browser" in x)
    cd, argv = line.split(" && ")
    assert cd == "cd notebooks", line  # so that Voila reads notebooks/voila.json
    argv = shlex.split(argv)
    argv[0] = str(B.BIN / "voila")
    log = tmp_path / "voila.log"
    with B.server(argv, folder, port, log, probe="/login") as (proc, _):
        yield f"http://127.0.0.1:{port}", proc, log


def _get(url: str) -> tuple[int, str]:
    try:
        with urllib.request.urlopen(url, timeout=60) as reply:
            return reply.status, reply.read().decode()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read().decode()


@pytest.mark.slow
def test_fifty_page_loads_hold_at_most_the_cap_of_kernels_and_idle_ones_are_culled(
        app_server):
    url, proc, log = app_server
    page = f"{url}/voila/render/tiny.ipynb"
    # without the token: the login page, and no kernel
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.build_opener(NoRedirect).open(page, timeout=10)
    assert refused.value.code == 302 and "/login" in refused.value.headers["Location"]
    assert _kernels(proc.pid) == 0

    seen = []
    with ThreadPoolExecutor(10) as pool:
        loads = [pool.submit(_get, f"{page}?token={TOKEN}") for _ in range(50)]
        while not all(f.done() for f in loads):
            seen.append(_kernels(proc.pid))
            time.sleep(0.05)
    replies = [f.result() for f in loads]
    codes = [code for code, _ in replies]
    assert set(codes) <= {200, 503} and codes.count(200) >= CAP, codes
    assert max(seen) <= CAP and _kernels(proc.pid) <= CAP, seen
    busy = next(body for code, body in replies if code == 503)
    assert BUSY in busy  # a page saying so, not a hang

    # no page is connected to them: gone after the idle time (+ the 1 s culling interval)
    B.wait_for(lambda: _kernels(proc.pid) == 0, IDLE + 15, "the idle kernels to be culled")
    assert "Culling 'idle' kernel" in log.read_text()
    code, body = _get(f"{page}?token={TOKEN}")  # and the server takes pages again
    assert code == 200 and "tiny" in body

    # a page that is open (its websocket connected, as a browser's) keeps its kernel
    kernel = re.search(r'"kernelId": "([0-9a-f-]+)"', body)[1]
    ws = f"ws://{url[7:]}/api/kernels/{kernel}/channels?token={TOKEN}"

    async def stay_connected():
        from tornado.websocket import websocket_connect

        conn = await websocket_connect(ws)
        await asyncio.sleep(IDLE + 3)
        alive = _kernels(proc.pid)
        conn.close()
        return alive

    assert asyncio.run(stay_connected()) == 1
    B.wait_for(lambda: _kernels(proc.pid) == 0, IDLE + 15, "the page's kernel, once closed")


class NoRedirect(urllib.request.HTTPRedirectHandler):
    def redirect_request(self, *args, **kwargs):
        return None


def test_make_lab_allows_root_as_root_only():
    """Jupyter Server refuses to run as root without --allow-root (containers, CI)."""
    lab = next(x for x in make_n("lab") if "jupyter lab" in x)
    assert ("--allow-root" in lab) == (os.geteuid() == 0), lab
    assert "--allow-root" not in next(x for x in make_n("lab", LAB_ARGS="") if "jupyter lab" in x)
