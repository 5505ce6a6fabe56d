"""What a user sees in a real browser (headless Chromium): every app of every widget notebook
renders in Voilà, every kind of app in JupyterLab, and every control, changed once, redraws
its figure.

Each test starts its server on 127.0.0.1 (a free port, no token) over a temporary copy of
the notebooks, and stops it and every kernel it started by PID. Screenshots of each app
before and after go to build/screens/ for a person to look at. Skipped, with the reason,
where Chromium/ChromeDriver or Selenium are missing (``make browser-check`` installs the
first two as root on Debian; CI is such a machine).
"""

import json
import os
import re
import shutil
import time
from pathlib import Path

import browser as B  # tests/browser.py (pytest puts tests/ on sys.path)
import pytest

pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(B.missing_browser() is not None,
                                 reason=B.missing_browser() or "")]

NOTEBOOKS = B.ROOT / "notebooks"


def app_count(path: Path) -> int:
    """How many apps a notebook displays (its outputs whose text is an app's summary)."""
    nb = json.loads(path.read_text())
    return sum(1 for c in nb["cells"] if c["cell_type"] == "code"
               for o in c.get("outputs", [])
               if "application/vnd.jupyter.widget-view+json" in o.get("data", {})
               and "".join(o["data"].get("text/plain", "")).startswith("interactive figure"))


WIDGET_NOTEBOOKS = [p.name for p in sorted(NOTEBOOKS.glob("*.ipynb")) if app_count(p)]


def app_kinds(path: Path) -> set[str]:
    """The app functions (``impact_app``, ...) whose apps a notebook displays."""
    nb = json.loads(path.read_text())
    return {kind for c in nb["cells"] if c["cell_type"] == "code"
            and any("application/vnd.jupyter.widget-view+json" in o.get("data", {})
                    for o in c.get("outputs", []))
            for kind in re.findall(r"(\w+_app)\(", "".join(c["source"]))}


def _first_of_each_kind(names: list[str]) -> list[str]:
    seen: set[str] = set()
    out = []
    for name in names:
        kinds = app_kinds(NOTEBOOKS / name)
        if kinds - seen:
            out.append(name)
        seen |= kinds
    return out


#: every page runs in Voilà (the apps' own way in); JupyterLab, whose widget manager is the
#: other one, runs the first notebook of each kind of app, so that no notebook executes
#: twice in a browser for one purpose (nbval has already run every one)
LAB_NOTEBOOKS = _first_of_each_kind(WIDGET_NOTEBOOKS)


def test_the_widget_notebooks_are_the_ones_with_apps():
    """The browser tests cover notebooks 02-08, 11 and 12 in Voilà and every kind of app in
    JupyterLab; a new app elsewhere joins automatically."""
    assert [n[:2] for n in WIDGET_NOTEBOOKS] == ["02", "03", "04", "05", "06", "07", "08",
                                                "11", "12"]
    assert [n[:2] for n in LAB_NOTEBOOKS] == ["02", "03", "04", "05", "06", "11", "12"]
    assert set().union(*map(app_kinds, (NOTEBOOKS / n for n in LAB_NOTEBOOKS))) == \
        set().union(*map(app_kinds, (NOTEBOOKS / n for n in WIDGET_NOTEBOOKS))) == {
            "moving_mass_app", "oscillator_app", "time_history_app", "roughness_app",
            "impact_app", "monte_carlo_app", "vehicle_app"}


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A temporary copy of the notebooks (a server never touches the committed ones)."""
    root = tmp_path_factory.mktemp("browser")
    shutil.copytree(NOTEBOOKS, root / "notebooks")
    shutil.copytree(B.ROOT / "docs", root / "docs")
    return root


@pytest.fixture(scope="module")
def driver():
    B.SCREENS.mkdir(parents=True, exist_ok=True)
    d = B.chrome()
    yield d
    B.quit_chrome(d)


def _root_flag():
    return ["--allow-root"] if os.geteuid() == 0 else []


@pytest.fixture(scope="module")
def lab(workdir, tmp_path_factory):
    port = B.free_port()
    argv = [str(B.BIN / "jupyter"), "lab", "--no-browser", *_root_flag(),
            "--ip=127.0.0.1", f"--port={port}", "--ServerApp.token=",
            "--ServerApp.password=", "--LabApp.expose_app_in_browser=True",
            "--ServerApp.open_browser=False", f"--ServerApp.root_dir={workdir / 'notebooks'}"]
    log = tmp_path_factory.mktemp("logs") / "lab.log"
    with B.server(argv, workdir / "notebooks", port, log, probe="/api") as (proc, started):
        yield f"http://127.0.0.1:{port}", proc, started


@pytest.fixture(scope="module")
def voila(workdir, tmp_path_factory):
    port = B.free_port()
    # run in the notebooks folder, so Voilà reads its voila.json (the extensions it loads)
    argv = [str(B.BIN / "voila"), "--no-browser", f"--port={port}", "--Voila.ip=127.0.0.1",
            "--ServerApp.token=", "."]
    log = tmp_path_factory.mktemp("logs") / "voila.log"
    with B.server(argv, workdir / "notebooks", port, log) as (proc, started):
        yield f"http://127.0.0.1:{port}", proc, started


def _one_picture_per_figure(driver, name):
    """Each stored figure is on the page once: an app shows its live figure, not also the
    static copy of its initial one that its MIME bundle carries for kernel-less pages."""
    shown = driver.execute_script(
        "return document.querySelectorAll('.jp-OutputArea-output img').length;")
    assert shown == _png_outputs(NOTEBOOKS / name), f"{name}: {shown} pictures on the page"


_KERNEL_READY = """
const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;
const k = w && w.sessionContext && w.sessionContext.session && w.sessionContext.session.kernel;
return !!(k && k.status === 'idle' && w.content && w.content.widgets.length);
"""
_RUN_STATE = """
const w = window.jupyterapp.shell.currentWidget;
const busy = [...w.node.querySelectorAll('.jp-InputPrompt')]
    .filter(e => e.textContent.includes('*')).length;
return [w.sessionContext.session.kernel.status, busy];
"""


@pytest.mark.parametrize("name", LAB_NOTEBOOKS)
def test_every_app_renders_and_redraws_in_jupyterlab(lab, driver, name):
    url, _, started = lab
    driver.get(f"{url}/lab/tree/{name}?reset")  # ?reset: only this notebook is open
    B.wait_for(lambda: driver.execute_script(_KERNEL_READY), 60, f"a kernel for {name}")
    driver.execute_script("window.jupyterapp.commands.execute('notebook:run-all-cells')")
    time.sleep(1.0)
    B.wait_for(lambda: driver.execute_script(_RUN_STATE) == ["idle", 0], 300,
               f"{name} to finish running")
    started |= B._children(lab[1].pid)  # its kernel, stopped with the server
    lines = B.exercise_apps(driver, f"lab-{name[:2]}", app_count(NOTEBOOKS / name))
    print("\n".join(lines))
    _one_picture_per_figure(driver, name)
    errors = B.severe_console_entries(driver)
    driver.execute_script("return window.jupyterapp.shell.currentWidget.sessionContext"
                          ".shutdown()")
    assert not errors, f"{name}: console errors: {errors[:3]}"


@pytest.mark.parametrize("name", WIDGET_NOTEBOOKS)
def test_every_app_renders_and_redraws_in_voila(voila, driver, name):
    url, _, started = voila
    driver.set_page_load_timeout(300)
    driver.get(f"{url}/voila/render/{name}")  # returns once every cell has run
    started |= B._children(voila[1].pid)
    lines = B.exercise_apps(driver, f"voila-{name[:2]}", app_count(NOTEBOOKS / name))
    print("\n".join(lines))
    _one_picture_per_figure(driver, name)
    assert "Traceback" not in B.page_text(driver), f"{name}: a cell failed in Voilà"
    errors = B.severe_console_entries(driver)
    driver.get("about:blank")  # leaving the page shuts its kernel down
    assert not errors, f"{name}: console errors: {errors[:3]}"


def test_no_notebook_stores_a_widget_that_is_not_an_app():
    """A progress bar or any other widget besides the apps (e.g. a tqdm bar closed with
    leave=False) is what Voilà and saved pages show as "model not found": the stored
    outputs of every notebook (what a kernel run produces) hold none."""
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        nb = json.loads(path.read_text())
        views = [o for c in nb["cells"] if c["cell_type"] == "code"
                 for o in c.get("outputs", [])
                 if "application/vnd.jupyter.widget-view+json" in o.get("data", {})]
        assert len(views) == app_count(path), f"{path.name}: a widget that is not an app"


def test_the_front_page_renders_in_voila(voila, driver):
    """00_start_here, the page a classroom opens first, as an app page: no widget error,
    no failed cell, no console error."""
    url, _, started = voila
    driver.get(f"{url}/voila/render/00_start_here.ipynb")
    started |= B._children(voila[1].pid)
    B.wait_for(lambda: "Key points" in B.page_text(driver), 30, "the front page to render")
    assert not B.widget_errors(driver), B.widget_errors(driver)
    assert "Traceback" not in B.page_text(driver), "a cell failed in Voilà"
    assert driver.find_elements("css selector", ".jp-OutputArea-output img"), "no figure"
    errors = B.severe_console_entries(driver)
    driver.save_screenshot(str(B.SCREENS / "voila-00.png"))
    driver.get("about:blank")
    assert not errors, f"console errors: {errors[:3]}"


# ---------------------------------------------------------------------- the HTML book
@pytest.fixture(scope="module")
def book(tmp_path_factory):
    """``make book`` (the committed notebooks, or build/notebooks after make reproduce),
    served over HTTP on 127.0.0.1 as a reader would open it."""
    import subprocess

    done = subprocess.run(["make", "-s", "book"], cwd=B.ROOT, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    port = B.free_port()
    log = tmp_path_factory.mktemp("logs") / "http.log"
    argv = [str(B.BIN / "python"), "-m", "http.server", str(port), "--bind", "127.0.0.1"]
    with B.server(argv, B.ROOT / "build" / "book", port, log):
        yield f"http://127.0.0.1:{port}"


def _png_outputs(path: Path) -> int:
    nb = json.loads(path.read_text())
    return sum(1 for c in nb["cells"] if c["cell_type"] == "code"
               for o in c.get("outputs", []) if "image/png" in o.get("data", {}))


def _check_links(driver, base: str) -> int:
    """Every link of the page to the book itself answers 200 and, with a #fragment, lands
    on an element of that id. Returns how many were checked."""
    import urllib.parse
    import urllib.request

    hrefs = driver.execute_script(
        "return [...document.querySelectorAll('a[href]')].map(a => a.href);")
    targets = {h for h in hrefs if h.startswith(base)}
    pages: dict[str, str] = {}
    for href in sorted(targets):
        url, _, fragment = href.partition("#")
        if url not in pages:
            with urllib.request.urlopen(url, timeout=10) as reply:
                assert reply.status == 200, href
                pages[url] = reply.read().decode("utf-8", "replace")
        if fragment:
            anchor = urllib.parse.unquote(fragment)
            assert f'id="{anchor}"' in pages[url], f"{href}: no element with id {anchor!r}"
    return len(targets)


def test_the_book_front_page_and_a_notebook_page(book, driver):
    """The front page is 00_start_here with its figures and a sidebar listing every page;
    a notebook page carries every stored figure (each app's initial figure included) and
    typeset mathematics; every internal link of both pages resolves; the console is clean
    (but for the favicon a bare HTTP server does not have)."""
    driver.get(f"{book}/index.html")
    B.wait_for(lambda: driver.current_url.endswith("notebooks/00_start_here.html"), 10,
               "the redirect to the front page")
    front = NOTEBOOKS / "00_start_here.ipynb"
    # the URL changes when the redirect starts, before the page has loaded: wait for it
    B.wait_for(lambda: driver.execute_script("return document.readyState") == "complete"
               and "Start here" in driver.title
               and driver.find_elements("css selector", ".cell_output img"), 20,
               "the front page to load")
    assert len(driver.find_elements("css selector", ".cell_output img")) == _png_outputs(front)
    sidebar = driver.execute_script(
        "return [...document.querySelectorAll('nav.bd-links a')].map(a => a.href);")
    for page in ["notebooks/01_derivation.html", "notebooks/10_fe_crosscheck.html",
                 "docs/MODEL.html", "docs/instructor.html"]:
        assert any(h.endswith(page) for h in sidebar), page
    checked = _check_links(driver, book)
    driver.save_screenshot(str(B.SCREENS / "book-front.png"))
    name = "08_impact_speed"
    driver.get(f"{book}/notebooks/{name}.html")
    B.wait_for(lambda: driver.find_elements("css selector", "mjx-container"), 20,
               "MathJax to typeset the page")
    figures = driver.find_elements("css selector", ".cell_output img")
    assert len(figures) == _png_outputs(NOTEBOOKS / f"{name}.ipynb") >= 2
    assert all(driver.execute_script("return arguments[0].naturalWidth", f) > 100
               for f in figures), "a figure did not load"
    checked += _check_links(driver, book)
    assert checked > 20
    driver.save_screenshot(str(B.SCREENS / "book-08.png"))
    errors = [e for e in B.severe_console_entries(driver) if "favicon.ico" not in e]
    assert not errors, errors[:3]
