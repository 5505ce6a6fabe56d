"""Helpers of the browser tests (tests/test_browser.py): servers started and stopped by PID,
headless Chromium through Selenium, and the apps found and driven as a user would.

Nothing here is a test; the module is imported by the tests only. Chromium and ChromeDriver
come from Debian's packages (``make browser-check`` installs them as root); a test skips
with the reason when they are missing.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCREENS = ROOT / "build" / "screens"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
BIN = Path(sys.executable).parent

#: a new figure must arrive this soon after a control changes (s)
REDRAW_LIMIT = 10.0

#: console entries a closed network causes and that change nothing on the page: Voilà's
#: template links Font Awesome from a CDN (the icons are not used by the apps)
KNOWN_OFFLINE = ("fontawesome",)


def missing_browser() -> str | None:
    """Why the browser tests cannot run here, or None."""
    for path in (CHROMIUM, CHROMEDRIVER):
        if not os.access(path, os.X_OK):
            return (f"{path} not found: install Debian's chromium and chromium-driver "
                    "(make browser-check does it as root)")
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (the test extra has it)"
    return None


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _children(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (from /proc), e.g. the kernels of a server."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in parents.items() if pp in frontier} - found
        found |= frontier
    return found


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is gone for our purpose
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@contextlib.contextmanager
def server(argv: list[str], cwd: Path, port: int, log: Path, probe: str = "/"):
    """Start a Jupyter server (Lab or Voilà) on 127.0.0.1:``port``, wait until it answers,
    and on exit stop it and every process it started (its kernels), by PID."""
    env = dict(os.environ)
    env.pop("MPLBACKEND", None)
    home = Path(tempfile.mkdtemp(prefix="vbi-jupyter-"))
    # a user's own JupyterLab state (open tabs, settings) never leaks into the test
    env.update(JUPYTER_RUNTIME_DIR=str(home / "runtime"),
               JUPYTERLAB_WORKSPACES_DIR=str(home / "workspaces"),
               JUPYTERLAB_SETTINGS_DIR=str(home / "settings"))
    # render every cell (JupyterLab 4 windowing would detach cells scrolled out of view)
    tracker = home / "settings" / "@jupyterlab" / "notebook-extension"
    tracker.mkdir(parents=True)
    (tracker / "tracker.jupyterlab-settings").write_text('{"windowingMode": "none"}')
    # and no "news"/update prompt over the apps (it would also try the network)
    notes = home / "settings" / "@jupyterlab" / "apputils-extension"
    notes.mkdir(parents=True)
    (notes / "notification.jupyterlab-settings").write_text(
        '{"fetchNews": "false", "checkForUpdates": false}')
    out = open(log, "w")
    proc = subprocess.Popen(argv, cwd=cwd, env=env, stdout=out, stderr=subprocess.STDOUT,
                            start_new_session=True)
    started: set[int] = set()
    try:
        deadline = time.monotonic() + 90
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"{argv[0]} exited ({proc.returncode}): "
                                   + log.read_text()[-2000:])
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}{probe}", timeout=2)
                break
            except OSError as exc:
                if time.monotonic() > deadline:
                    raise RuntimeError(f"{argv[0]} did not answer on port {port} in 90 s") \
                        from exc
                time.sleep(0.5)
        yield proc, started
    finally:
        started |= _children(proc.pid)
        for pid in [proc.pid, *started]:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        deadline = time.monotonic() + 10
        while any(_alive(p) for p in started) and time.monotonic() < deadline:
            time.sleep(0.2)
        for pid in started:
            if _alive(pid):
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
        out.close()
        shutil.rmtree(home, ignore_errors=True)
        left = [p for p in started if _alive(p)]
        assert not left, f"processes left running after the server stopped: {left}"


def chrome(width=1024, height=1300):
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    options = Options()
    options.binary_location = CHROMIUM
    profile = tempfile.mkdtemp(prefix="vbi-chromium-")
    # the flags a closed network needs: no background fetches, no first-run pages
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
                 f"--window-size={width},{height}", f"--user-data-dir={profile}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_script_timeout(30)
    driver._vbi_profile = profile
    return driver


def quit_chrome(driver) -> None:
    driver.quit()
    shutil.rmtree(driver._vbi_profile, ignore_errors=True)


def severe_console_entries(driver) -> list[str]:
    """The SEVERE entries of the browser console since the last call, except the known
    offline font fetches."""
    return [e["message"] for e in driver.get_log("browser")
            if e["level"] == "SEVERE" and not any(k in e["message"] for k in KNOWN_OFFLINE)]


def wait_for(predicate, timeout: float, what: str, interval: float = 0.2):
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(interval)


# ------------------------------------------------------------------------ the apps
#: an app is a VBox whose children are a row of controls and an Output
_APPS_JS = """
return [...document.querySelectorAll('.widget-vbox')].filter(
    v => v.querySelector(':scope > .widget-output') && v.querySelector(':scope > .widget-hbox'));
"""


def apps(driver):
    return driver.execute_script(_APPS_JS)


def page_text(driver) -> str:
    return driver.find_element("tag name", "body").text


def widget_errors(driver) -> list[str]:
    text = page_text(driver)
    return [bad for bad in ("Error displaying widget", "Loading widget", "model not found")
            if bad in text]


def figure_src(app) -> str:
    """The data URL of the app's figure (read in one script: the output is replaced as a
    whole on every redraw, so an element handle could go stale between two calls)."""
    return app.parent.execute_script(
        "const i = arguments[0].querySelector(':scope > .widget-output img');"
        "return i ? i.src : '';", app)


def status(app) -> str:
    return app.parent.execute_script(
        "const l = arguments[0].querySelectorAll(':scope > .widget-hbox > .widget-label');"
        "return l.length ? l[l.length - 1].textContent : '';", app)


def summary(app) -> str:
    """The summary line printed under the app's figure."""
    return app.parent.execute_script(
        "const o = arguments[0].querySelector(':scope > .widget-output');"
        "return o ? o.innerText.trim() : '';", app)


def controls(app) -> list:
    """The app's controls in order: (kind, element)."""
    row = app.find_element("css selector", ":scope > .widget-hbox")
    found = []
    for el in row.find_elements("css selector", ":scope > *"):
        classes = el.get_attribute("class").split()
        for kind in ("widget-slider", "widget-dropdown", "widget-checkbox", "widget-text"):
            if kind in classes:
                found.append((kind.removeprefix("widget-"), el))
    return found


def describe(kind, el) -> str:
    label = el.find_elements("css selector", ".widget-label")
    return f"{kind} {label[0].text if label else '?'}"


def change(driver, kind: str, el) -> None:
    """Change one control once, as a user would: an arrow key on a slider, the next entry
    of a dropdown, a click on a checkbox, a new number typed into a text box."""
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import Select

    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", el)
    if kind == "slider":
        readout = el.find_element("css selector", ".widget-readout")
        before = readout.text
        handle = el.find_element("css selector", ".noUi-handle")
        handle.click()
        handle.send_keys(Keys.ARROW_RIGHT)
        time.sleep(0.1)
        if readout.text == before:  # at its maximum: one step down instead
            handle.send_keys(Keys.ARROW_LEFT)
    elif kind == "dropdown":
        select = Select(el.find_element("tag name", "select"))
        # the next entry (cyclic): a road class C goes to D, not to "none", so the later
        # controls (the seed) still act on the figure
        names = [o.text for o in select.options]
        current = names.index(select.first_selected_option.text)
        select.select_by_visible_text(names[(current + 1) % len(names)])
    elif kind == "checkbox":
        el.find_element("css selector", "input").click()
    elif kind == "text":
        box = el.find_element("css selector", "input")
        value = box.get_attribute("value")
        box.click()
        box.send_keys(Keys.END, Keys.BACKSPACE * len(value or "0"), str(int(value or 0) + 1),
                      Keys.ENTER)
    else:  # pragma: no cover - controls() returns only the kinds above
        raise ValueError(kind)


def exercise_apps(driver, prefix: str, expected: int) -> list[str]:
    """Every app on the page renders a figure; every control changed once gives a new
    figure within REDRAW_LIMIT and the status line is clear afterwards. Screenshots go to
    build/screens/. Returns one line per change (control, seconds)."""
    SCREENS.mkdir(parents=True, exist_ok=True)
    found = wait_for(lambda: (a := apps(driver)) and len(a) >= expected
                     and all(figure_src(x) for x in a) and a, 300,
                     f"{expected} app(s) with a figure on {prefix}")
    assert len(found) == expected, f"{prefix}: {len(found)} apps, expected {expected}"
    assert not widget_errors(driver), f"{prefix}: {widget_errors(driver)}"
    lines = []
    for k, app in enumerate(found):
        driver.execute_script("arguments[0].scrollIntoView();", app)
        app.screenshot(str(SCREENS / f"{prefix}-app{k + 1}-initial.png"))
        items = controls(app)
        assert items, f"{prefix} app {k + 1}: no controls found"
        for kind, el in items:
            before = figure_src(app)
            start = time.monotonic()
            change(driver, kind, el)
            wait_for(lambda a=app, b=before: figure_src(a) not in ("", b) and status(a) == "",
                     REDRAW_LIMIT, f"a new figure after changing {describe(kind, el)} "
                     f"({prefix} app {k + 1})", interval=0.1)
            assert not status(app).startswith("error"), status(app)
            assert summary(app), f"{prefix} app {k + 1}: no summary line under the figure"
            lines.append(f"{prefix} app {k + 1}: {describe(kind, el)} "
                         f"{time.monotonic() - start:.2f} s")
        app.screenshot(str(SCREENS / f"{prefix}-app{k + 1}-changed.png"))
    assert not widget_errors(driver), f"{prefix}: {widget_errors(driver)}"
    return lines
