"""Fixtures for the browser tests (conventions in README.md beside this file).

One headless Debian Chromium serves the whole session; one throwaway JupyterLab server and one
Lab page in it serve test_widgets.py (JupyterLab's front end loads once, about 5 s of CPU, and
both stop when that file ends); each widget notebook opens
in a tab of that page, Run-All'ed once, shared by that notebook's tests, and is closed with its
kernel when they end (the copy served holds only its code cells tagged ``widget``:
notebook_slice.py).
Playwright is imported lazily so that collection works (and tests skip) without it.
`voila_app` (for test_voila.py) serves one notebook with Voila, as `make app` does, per call.
"""
import contextlib
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import types
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from notebook_slice import load, widget_notebooks, widget_slice

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
CHROMIUM = os.environ.get("CSLQR_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
EXPECT_MS = 60_000    # every wait after one slider move (Playwright's own default is 5 s)
RUN_ALL_MS = 300_000  # Run All of a real notebook under CSLQR_FAST=1, same budget as nbmake
SCREENSHOT_DIR = Path(os.environ.get("CSLQR_SCREENSHOT_DIR",
                                     REPO / "test-artifacts" / "screenshots")).resolve()
SCREENSHOTS = []      # paths saved this session, listed in the terminal summary
_NO_MOTION = """document.addEventListener('DOMContentLoaded', () => {
  const style = document.createElement('style');
  style.textContent = '*, *::before, *::after { animation: none !important; transition: none !important; }';
  document.head.appendChild(style);
});"""


def _missing_browser():
    """Why the browser tests cannot run here, or None."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright Python package is not importable"
    if not os.access(CHROMIUM, os.X_OK):
        return f"no Chromium at {CHROMIUM} (apt-get install chromium, or set CSLQR_CHROMIUM)"
    return None


@pytest.fixture(scope="session")
def browser_context(tmp_path_factory):
    """A persistent Chromium context on an empty profile; skips (or fails) if unavailable."""
    reason = _missing_browser()
    if reason:
        if os.environ.get("CSLQR_REQUIRE_BROWSER") == "1":
            pytest.fail(f"CSLQR_REQUIRE_BROWSER=1 but {reason}", pytrace=False)
        pytest.skip(f"browser tests skipped: {reason}")
    from playwright.sync_api import expect, sync_playwright
    expect.set_options(timeout=EXPECT_MS)
    with sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")), executable_path=CHROMIUM,
            headless=True, args=CHROMIUM_ARGS, viewport={"width": 1280, "height": 900},
            reduced_motion="reduce")
        # No CSS animation or transition on any page: headless Chromium draws every frame of
        # Lab's busy indicators while a kernel computes, and the tests read the DOM, not motion
        # (the widget and Voila tests: 81 -> 68 CPU-s of Chromium, measured).
        context.add_init_script(_NO_MOTION)
        context.set_default_timeout(EXPECT_MS)
        yield context
        context.close()


def _write_settings(settings):
    """Lab user settings: no news/update toast over the page, every cell attached to the DOM."""
    for plugin, values in {"apputils-extension/notification": {"fetchNews": "false",
                                                               "checkForUpdates": False},
                           "notebook-extension/tracker": {"windowingMode": "none"}}.items():
        path = settings / "@jupyterlab" / f"{plugin}.jupyterlab-settings"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(values))


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(proc):
    """SIGTERM the server's process group (the server shuts its kernels down), SIGKILL if stuck."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)  # pgid == pid: started with start_new_session=True
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=20)
            return
        except subprocess.TimeoutExpired:
            continue


# The Lab server and its page are module-scoped: only test_widgets.py uses them, and its xdist
# worker goes on to other files afterwards; an idle Lab page costs about 2 CPU-s a minute
# (measured), which a session scope kept paying until the worker ended.
@pytest.fixture(scope="module")
def lab_server(tmp_path_factory, browser_context):
    """JupyterLab on 127.0.0.1 serving copies of the widget notebooks; yields .url and .log."""
    base = tmp_path_factory.mktemp("jupyterlab")
    root = base / "root"  # copies, so autosave never touches the committed notebooks
    for nb in widget_notebooks():  # each cut to its widget's cells (notebook_slice.py)
        (root / nb.parent.name).mkdir(parents=True, exist_ok=True)
        (root / nb.parent.name / nb.name).write_text(json.dumps(widget_slice(load(nb)), indent=1),
                                                     encoding="utf-8")
    _write_settings(base / "settings")
    env = {**os.environ, "JUPYTER_CONFIG_DIR": str(base / "config"),
           "JUPYTER_RUNTIME_DIR": str(base / "runtime"), "CSLQR_FAST": "1",
           "MPLBACKEND": "module://matplotlib_inline.backend_inline"}  # as in the notebooks
    port = _free_port()
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", "--allow-root", "--ip=127.0.0.1",
           f"--port={port}", "--ServerApp.port_retries=0", "--ServerApp.token=",
           "--ServerApp.password=", f"--ServerApp.root_dir={root}",
           f"--LabApp.user_settings_dir={base / 'settings'}",
           f"--LabApp.workspaces_dir={base / 'workspaces'}",
           "--LabApp.expose_app_in_browser=True"]  # window.jupyterapp: kernel and cell state
    log_path = base / "server.log"
    with open(log_path, "w") as log:
        proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    try:
        for _ in range(300):  # readiness poll, about 60 s at most
            try:
                urllib.request.urlopen(f"{url}/api/status", timeout=2).close()
                break
            except OSError:
                pass
            try:  # doubles as the poll interval; returns at once if the server died
                proc.wait(timeout=0.2)
                pytest.fail(f"JupyterLab exited ({proc.returncode}):\n"
                            f"{log_path.read_text()[-3000:]}")
            except subprocess.TimeoutExpired:
                pass
        else:
            pytest.fail(f"JupyterLab did not come up on {url}; log: {log_path}")
        yield types.SimpleNamespace(url=url, log=log_path)
    finally:
        _stop(proc)


@pytest.fixture(scope="module")
def lab_page(browser_context, lab_server):
    """One JupyterLab page for the module (?reset: no tabs restored from an earlier session),
    ready when the app has restored its layout; each LabNotebook opens a tab in it."""
    page = browser_context.new_page()
    page.goto(f"{lab_server.url}/lab?reset")
    page.wait_for_function("() => window.jupyterapp?.commands?.hasCommand('docmanager:open')",
                           timeout=RUN_ALL_MS)
    page.evaluate("() => window.jupyterapp.restored")
    yield page
    page.close()


# JavaScript run in the page. `id` names the notebook panel this tab opened.
_PANEL = "const panel = [...window.jupyterapp.shell.widgets('main')].find(w => w.id === id);"
# Open a notebook (path relative to the server's root) in a new tab; resolves to its panel's id.
_OPEN = """async (path) => {
  const panel = await window.jupyterapp.commands.execute('docmanager:open', {path});
  await panel.context.ready;
  window.jupyterapp.shell.activateById(panel.id);
  return panel.id;
}"""
_IDLE = _PANEL + """
  const kernel = panel?.sessionContext?.session?.kernel;
  if (!kernel || kernel.status !== 'idle') return false;
  // Done when every non-empty code cell ran to completion, or an error came (Run All stops there).
  return window.cslqrErrors[id].length > 0 || Array.from(panel.content.model.cells).every(c =>
    c.type !== 'code' || !c.sharedModel.getSource().trim()
    || (c.executionCount !== null && c.executionState !== 'running'));"""
# Record every error the kernel reports on this tab's iopub channel, including those raised by a
# widget callback outside its Output (Lab shows those only in its log console).
_RECORD_ERRORS = _PANEL + """
  const errors = (window.cslqrErrors ??= {})[id] = [];
  panel.sessionContext.iopubMessage.connect((_, msg) => {
    const c = msg.content, type = msg.header.msg_type;
    if (type === 'error') errors.push(`${c.ename}: ${c.evalue}`);
    if (type === 'stream' && c.name === 'stderr' && c.text.includes('Traceback'))
      errors.push(c.text.trim().split('\\n').slice(-3).join(' | '));
  });"""


class LabNotebook:
    """One notebook open in a Lab tab: the page object the tests talk to."""

    def __init__(self, page, server, notebook):
        from playwright.sync_api import TimeoutError, expect
        self._expect, self._timeout_error = expect, TimeoutError
        self.path, self.log, self.page = notebook, server.log, page
        self.metadata = json.loads(notebook.read_text(encoding="utf-8"))["metadata"]
        # Opened in the session's Lab page (lab_page), as File > Open would: a new tab, current.
        self.id = page.evaluate(_OPEN, f"{notebook.parent.name}/{notebook.name}")
        self._wait_for(f"(id) => {{ {_PANEL} return panel?.sessionContext?.session?.kernel"
                       "?.status === 'idle' && window.jupyterapp.shell.currentWidget === panel; }",
                       self.id, RUN_ALL_MS, f"{notebook.name}: no idle kernel")
        self.panel = self.page.locator(f'[id="{self.id}"]')
        self.js(_RECORD_ERRORS)

    def js(self, body):
        return self.page.evaluate(f"(id) => {{ {body} }}", self.id)

    def _wait_for(self, expression, arg, timeout, what):
        """page.wait_for_function, failing with `what` and the end of the server log."""
        try:
            self.page.wait_for_function(expression, arg=arg, timeout=timeout)
        except self._timeout_error:
            raise AssertionError(f"{what} within {timeout / 1000:.0f} s; end of the server log:"
                                 f"\n{self.log.read_text()[-3000:]}") from None

    def wait_idle(self, timeout=EXPECT_MS):
        """Kernel idle and no cell queued or running; the status bar agrees."""
        self._wait_for(f"(id) => {{ {_IDLE} }}", self.id, timeout, "the kernel did not go idle")
        self._expect(self.page.locator("#jp-main-statusbar")).to_contain_text("Idle")

    def run_all(self):
        """Clear stale outputs, then menu Run -> Run All Cells, and wait for the kernel."""
        self.page.evaluate("() => window.jupyterapp.commands"
                           ".execute('notebook:clear-all-cell-outputs')")
        self.page.locator(".lm-MenuBar-itemLabel").filter(has_text=_exact("Run")).click()
        self.page.locator(".lm-Menu-itemLabel").filter(has_text=_exact("Run All Cells")).click()
        self.wait_idle(timeout=RUN_ALL_MS)

    def _labelled(self, description):
        """Sliders labelled exactly `description`, as a relative locator (usable in `has=`)."""
        label = self.page.locator(".widget-label").filter(has_text=_exact(description))
        return self.page.locator(".widget-slider").filter(has=label)

    def cell(self, description):
        """The first code cell of this notebook showing such a slider."""
        return self.panel.locator(".jp-CodeCell").filter(has=self._labelled(description)).first

    def slider(self, description):
        """That slider, or None."""
        cell = self.cell(description)
        return cell.locator(self._labelled(description)).first if cell.count() else None

    def plot(self, description):
        """The figure in the widget Output beside that slider."""
        return self.cell(description).locator(".widget-output .jp-OutputArea-output img")

    def cell_images(self, description):
        """Every image in the output of the cell showing that slider (inside the widget or not)."""
        return self.cell(description).locator(".jp-Cell-outputArea img")

    def widget_output(self, description):
        return self.cell(description).locator(".widget-output")

    @contextlib.contextmanager
    def redraw(self, description):
        """Around an action: afterwards wait until the Output beside that slider has new content
        (a new figure, a message, a traceback) and the kernel is idle again."""
        output = self.widget_output(description).element_handle()
        before = output.inner_html()
        yield
        self._wait_for("([out, old, id]) => out.innerHTML !== old || window.cslqrErrors[id].length",
                       [output, before, self.id], EXPECT_MS,
                       f"the Output beside {description!r} did not change (nor did an error come)")
        self.wait_idle()

    def errors(self):
        """Errors the kernel reported since the last call, and stderr tracebacks shown anywhere
        in the notebook (so each error fails the test that caused it, and the ones after)."""
        stderr = '.jp-RenderedText[data-mime-type="application/vnd.jupyter.stderr"]'
        tracebacks = [t[:500] for t in self.panel.locator(stderr).all_inner_texts()
                      if "Traceback" in t]
        return self.js("return window.cslqrErrors[id].splice(0);") + tracebacks

    def screenshot(self, name):
        SCREENSHOT_DIR.mkdir(parents=True, exist_ok=True)
        path = SCREENSHOT_DIR / f"{name}.png"
        widgets = self.panel.locator(".jp-Cell-outputArea").filter(
            has=self.page.locator(".widget-slider"))
        if widgets.count():
            widgets.first.scroll_into_view_if_needed()  # show the sliders and figure, not the code
        self.page.screenshot(path=str(path))
        SCREENSHOTS.append(path)
        print(f"screenshot: {path}")
        return path

    def close(self):
        """Stop this tab's kernel and close the tab (dispose: no "save changes?" dialog); the
        page stays for the next notebook."""
        self.js(_PANEL + " return panel.sessionContext.shutdown().then(() => panel.dispose());")


def _exact(text):
    return re.compile(rf"^\s*{re.escape(text)}\s*$")


@pytest.fixture(scope="module", params=widget_notebooks(),
                ids=lambda p: f"{p.parent.name}/{p.stem}")
def lab_notebook(request, lab_page, lab_server):
    """The notebook opened in Lab with all cells run; a final screenshot when its tests end."""
    nb = LabNotebook(lab_page, lab_server, request.param)
    try:
        nb.run_all()
        yield nb
    finally:  # also after a failed Run All: the picture says what went wrong
        nb.screenshot(f"{request.param.stem}-final")
        nb.close()


# ----------------------------------------------------------------------------- Voila (`make app`)
VOILA_CELL_TIMEOUT_S = 120  # --VoilaExecutor.timeout: a page stuck on "Executing N of M" ends
RENDER_MS = RUN_ALL_MS      # Voila executes the whole notebook before the page is complete

# Installed before the page's own scripts: record every error the kernel sends over the page's
# websockets (cell errors, and tracebacks of widget callbacks, which Voila shows nowhere). Frames
# use Jupyter's v1 binary protocol; their JSON parts are plain UTF-8, so a text search suffices.
_RECORD_WS_ERRORS = r"""(() => {
window.cslqrErrors = [];
const NativeWebSocket = window.WebSocket;
const field = (text, name) => {  // a JSON string field of the message, decoded
  const m = text.match(new RegExp(`"${name}":\\s*"((?:[^"\\\\]|\\\\.)*)"`));
  try { return m ? JSON.parse(`"${m[1]}"`) : ''; } catch (e) { return m[1]; }
};
const check = (text) => {
  if (/"msg_type":\s*"error"/.test(text))
    window.cslqrErrors.push(`${field(text, 'ename')}: ${field(text, 'evalue')}`);
  else if (/"msg_type":\s*"stream"/.test(text) && /"name":\s*"stderr"/.test(text)
           && text.includes('Traceback'))
    window.cslqrErrors.push(field(text, 'text').trim().split('\n').slice(-3).join(' | '));
};
window.WebSocket = class extends NativeWebSocket {
  constructor(...args) {
    super(...args);
    this.addEventListener('message', (event) => {
      const data = event.data;
      if (typeof data === 'string') check(data);
      else if (data instanceof ArrayBuffer) check(new TextDecoder().decode(data));
      else if (data instanceof Blob) data.text().then(check);
    });
  }
};
})();"""
# Voila removes #loading once every cell ran (window.voila_finish); the widgets render after that.
_VOILA_DONE = """() => !document.getElementById('loading') && (window.cslqrErrors.length > 0
  || document.querySelector('.widget-output .jp-OutputArea-output img, .jp-OutputArea-output'
                            + '[data-mime-type="application/vnd.jupyter.stderr"]') !== null)"""


def _missing_voila():
    try:
        import voila  # noqa: F401
    except ImportError:
        return "voila is not importable (pip install voila; pinned in environment.txt)"
    return None


def _wait_until_up(proc, url, log_path, what):
    """Poll `url` with HEAD until the server answers (a GET on Voila's / would start a kernel)."""
    for _ in range(300):  # about 60 s at most
        try:
            urllib.request.urlopen(urllib.request.Request(url, method="HEAD"), timeout=2).close()
            return
        except urllib.error.HTTPError:
            return        # any HTTP answer means it is up (Voila answers HEAD with 405)
        except OSError:
            pass
        try:  # doubles as the poll interval; returns at once if the server died
            proc.wait(timeout=0.2)
            pytest.fail(f"{what} exited ({proc.returncode}):\n{log_path.read_text()[-3000:]}")
        except subprocess.TimeoutExpired:
            pass
    pytest.fail(f"{what} did not come up on {url}; log: {log_path}")


class VoilaPage:
    """A notebook rendered by Voila in one tab: the page object the Voila tests talk to.

    Slider and figure lookups mirror LabNotebook's (same selectors, same conventions)."""

    def __init__(self, context, url, notebook, log):
        from playwright.sync_api import TimeoutError, expect
        self._expect, self._timeout_error = expect, TimeoutError
        self.path, self.log = notebook, log
        self.metadata = json.loads(notebook.read_text(encoding="utf-8"))["metadata"]
        self.page = context.new_page()
        self.page.add_init_script(_RECORD_WS_ERRORS)
        self.page.goto(url, wait_until="commit")  # Voila streams the page while it executes
        self._wait_for(_VOILA_DONE, None, RENDER_MS, "Voila did not finish rendering")

    def _wait_for(self, expression, arg, timeout, what):
        try:
            self.page.wait_for_function(expression, arg=arg, timeout=timeout)
        except self._timeout_error:
            raise AssertionError(f"{what} within {timeout / 1000:.0f} s; end of the Voila log:"
                                 f"\n{self.log.read_text()[-3000:]}") from None

    def _labelled(self, description):
        label = self.page.locator(".widget-label").filter(has_text=_exact(description))
        return self.page.locator(".widget-slider").filter(has=label)

    def box(self, description):
        """The innermost widget box holding that slider and an Output (one InteractiveFigure)."""
        return self.page.locator(".widget-box").filter(has=self._labelled(description)).filter(
            has=self.page.locator(".widget-output")).last

    def slider(self, description):
        """That slider, or None."""
        sliders = self._labelled(description)
        return sliders.first if sliders.count() else None

    def plot(self, description):
        return self.box(description).locator(".widget-output .jp-OutputArea-output img")

    def widget_output(self, description):
        return self.box(description).locator(".widget-output")

    @contextlib.contextmanager
    def redraw(self, description):
        """Around an action: afterwards wait until the Output beside that slider has new content
        (a new figure, a message, a traceback), or an error came."""
        output = self.widget_output(description).element_handle()
        before = output.inner_html()
        yield
        self._wait_for("([out, old]) => out.innerHTML !== old || window.cslqrErrors.length",
                       [output, before], EXPECT_MS,
                       f"the Output beside {description!r} did not change (nor did an error come)")

    def errors(self):
        """Kernel errors seen on the websockets since the last call, and error outputs or Voila's
        own error notes on the page."""
        stderr = '.jp-RenderedText[data-mime-type="application/vnd.jupyter.stderr"]'
        shown = [t[:500] for t in self.page.locator(stderr).all_inner_texts() if "Traceback" in t]
        body = self.page.locator("body").inner_text()
        shown += [f"Voila: {note}" for note in ("There was an error when executing cell",
                                                "Cell execution timed out") if note in body]
        return self.page.evaluate("() => window.cslqrErrors.splice(0)") + shown

    def screenshot(self, name):
        SCREENSHOT_DIR.mkdir(parents=True, exist_ok=True)
        path = SCREENSHOT_DIR / f"{name}.png"
        sliders = self.page.locator(".widget-slider")
        if sliders.count():
            sliders.first.scroll_into_view_if_needed()
        self.page.screenshot(path=str(path))
        SCREENSHOTS.append(path)
        print(f"screenshot: {path}")
        return path

    def close(self):
        self.page.close()  # Voila keeps the kernel until its server stops (BROWSER.md)


@pytest.fixture(scope="module")
def voila_app(tmp_path_factory, browser_context):
    """A factory: ``voila_app(notebook)`` serves a copy of `notebook` with Voila (127.0.0.1, a
    free port, CSLQR_FAST=1, tracebacks shown, a per-cell timeout) as ``make app`` does, and
    returns it opened in a tab (a VoilaPage). Every server is stopped by pid at module end.
    Skips (or fails under CSLQR_REQUIRE_BROWSER=1) without voila."""
    reason = _missing_voila()
    if reason:
        if os.environ.get("CSLQR_REQUIRE_BROWSER") == "1":
            pytest.fail(f"CSLQR_REQUIRE_BROWSER=1 but {reason}", pytrace=False)
        pytest.skip(f"Voila tests skipped: {reason}")
    procs, pages = [], []

    def start(notebook):
        base = tmp_path_factory.mktemp("voila")
        root = base / notebook.parent.name  # a copy: nothing can write to the committed file
        root.mkdir()
        shutil.copy(notebook, root / notebook.name)
        env = {**os.environ, "JUPYTER_CONFIG_DIR": str(base / "config"),
               "JUPYTER_RUNTIME_DIR": str(base / "runtime"), "CSLQR_FAST": "1",
               "MPLBACKEND": "module://matplotlib_inline.backend_inline"}
        port = _free_port()
        cmd = [sys.executable, "-m", "voila", notebook.name, "--no-browser",
               "--Voila.ip=127.0.0.1", f"--port={port}", "--Voila.port_retries=0",
               f"--Voila.connection_dir_root={base}", "--show_tracebacks=True",
               f"--VoilaExecutor.timeout={VOILA_CELL_TIMEOUT_S}"]
        log_path = base / "voila.log"
        with open(log_path, "w") as log:
            procs.append(subprocess.Popen(cmd, cwd=root, env=env, stdout=log,
                                          stderr=subprocess.STDOUT, start_new_session=True))
        url = f"http://127.0.0.1:{port}/"
        _wait_until_up(procs[-1], url, log_path, "Voila")
        pages.append(VoilaPage(browser_context, url, notebook, log_path))
        return pages[-1]

    try:
        yield start
    finally:
        for page in pages:
            page.close()
        for proc in procs:
            _stop(proc)


def pytest_terminal_summary(terminalreporter):
    if SCREENSHOTS:
        terminalreporter.write_sep("-", "browser screenshots")
        for path in SCREENSHOTS:
            terminalreporter.write_line(str(path))
