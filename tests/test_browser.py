"""End to end in a real browser: JupyterLab runs a notebook with the four widgets in
headless Chromium (Debian's, driven by Playwright; no browser is downloaded) and the
widgets really render and talk to the kernel: the module view's scope marks and legend,
and the dashboard, player and inspector on a run through a fault.

Skipped only where Chromium is absent and not in CI; with ``CI=true`` it must run.
``MULTIPED_SCREENSHOT_DIR=docs/img`` also saves the screenshots there (for the README).
"""

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

HERE = Path(__file__).parent
NOTEBOOK = HERE / "browser" / "widgets.ipynb"
WIDGETS = (
    "multiped-rule-inspector",
    "multiped-module-view",
    "multiped-training-dashboard",
    "multiped-gait-player",
)
ERRORS = (
    "Error displaying widget",
    "Error rendering",
    "Click to show javascript error",  # ipywidgets 8's error view
    "Traceback",
    "Failed to load model",
)


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for_server(url: str, proc: subprocess.Popen, log: Path, timeout: float = 120) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise RuntimeError(f"JupyterLab exited ({proc.returncode}):\n{log.read_text()[-3000:]}")
        try:
            with urllib.request.urlopen(url, timeout=2) as r:
                if r.status == 200:
                    return
        except OSError:
            time.sleep(0.3)
    raise RuntimeError(f"JupyterLab did not answer in {timeout} s:\n{log.read_text()[-3000:]}")


@pytest.fixture
def jupyterlab(tmp_path):
    """A JupyterLab server on a free port with a token, serving a temp copy of the notebook."""
    root = tmp_path / "nb"
    root.mkdir()
    shutil.copy(NOTEBOOK, root / NOTEBOOK.name)
    port, token = _free_port(), f"multiped-{os.getpid()}-{time.monotonic_ns()}"
    env = {
        **os.environ,
        "JUPYTER_RUNTIME_DIR": str(tmp_path / "runtime"),
        "JUPYTER_CONFIG_DIR": str(tmp_path / "config"),
        "JUPYTERLAB_SETTINGS_DIR": str(tmp_path / "settings"),
        "JUPYTERLAB_WORKSPACES_DIR": str(tmp_path / "workspaces"),
        "MPLBACKEND": "Agg",
    }
    # start the notebook's kernel without asking; no news pop-up
    for plugin, value in (
        ("notebook-extension/tracker", {"autoStartDefaultKernel": True}),
        ("apputils-extension/notification", {"fetchNews": "false", "checkForUpdates": False}),
    ):
        f = tmp_path / "settings" / "@jupyterlab" / f"{plugin}.jupyterlab-settings"
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(json.dumps(value))
    log = tmp_path / "jupyterlab.log"
    cmd = [
        sys.executable,
        "-m",
        "jupyterlab",
        "--no-browser",
        "--allow-root",
        "--ip=127.0.0.1",
        f"--port={port}",
        f"--IdentityProvider.token={token}",
        f"--ServerApp.root_dir={root}",
        "--ServerApp.port_retries=0",
        "--LabApp.news_url=",
        "--LabServerApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
    ]
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=out, stderr=subprocess.STDOUT)
    try:
        base = f"http://127.0.0.1:{port}"
        _wait_for_server(f"{base}/api/status?token={token}", proc, log)
        yield {"url": f"{base}/lab/tree/{NOTEBOOK.name}?token={token}", "log": log}
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture
def chromium():
    """Debian's chromium; missing: skip, but fail in CI (CI=true)."""
    path = _chromium()
    if path is None:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("CI=true but Debian's chromium is missing (apt-get install -y chromium)")
        pytest.skip("chromium is not installed (apt-get install -y chromium)")
    return path


def test_widgets_render_in_chromium(chromium, jupyterlab, tmp_path):
    from playwright import sync_api

    shots = [tmp_path]
    if os.environ.get("MULTIPED_SCREENSHOT_DIR"):
        shots.append(Path(os.environ["MULTIPED_SCREENSHOT_DIR"]))
        shots[-1].mkdir(parents=True, exist_ok=True)

    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=chromium,
            headless=True,
            args=["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
        )
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1800})
            page.set_default_timeout(30_000)
            page.goto(jupyterlab["url"])
            # the notebook is open and its kernel idle
            page.wait_for_selector(".jp-Notebook .jp-Cell", state="attached")
            page.wait_for_selector(".jp-StatusBar-TextItem:has-text('Python 3 (ipykernel) | Idle')")
            # Run > Run All Cells, through the menu as a person would
            page.locator(".lm-MenuBar-item", has_text="Run").first.click()
            page.locator(".lm-Menu-item", has_text="Run All Cells").first.click()
            try:
                # (two training runs: on a machine shared with other work, minutes)
                page.wait_for_selector(
                    ".jp-OutputArea-output:has-text('all cells ran')", timeout=240_000
                )
                insp = page.locator(".multiped-rule-inspector").first
                insp.wait_for(state="visible")
                for name in WIDGETS[1:]:
                    page.locator(f".{name}").first.wait_for(state="visible")
                page.wait_for_selector(".multiped-training-dashboard :text('tick 300')")
                for sel in (
                    ".multiped-training-dashboard.fault-run :text('tick 200')",
                    ".multiped-gait-player.fault-run :text('faults now')",
                    ".multiped-rule-inspector.fault-run :text('faults')",
                    ".scoped-view .mpl-scope-legend",
                ):
                    page.wait_for_selector(sel)
            except sync_api.Error:
                page.screenshot(path=str(tmp_path / "failure.png"), full_page=True)
                text = page.locator("body").inner_text()
                pytest.fail(f"the widgets did not render (see {tmp_path}/failure.png):\n{text}")
            assert page.locator(".jupyter-widgets").count() > 5
            text = page.locator(".jp-Notebook").inner_text()
            for bad in ERRORS:
                assert bad not in text, f"{bad!r} in the notebook:\n{text[-2000:]}"
            assert page.locator(".jupyter-widgets-error-widget").count() == 0
            assert "accepted rules" in insp.inner_text()
            # the widget talks to the kernel: filter to module-specific rules
            insp.locator("select").first.select_option("module")
            page.wait_for_function(
                "() => { const t = document.querySelector('.multiped-rule-inspector table');"
                " return t && !t.innerText.includes('general\\t'); }"
            )
            table = insp.locator("table").first.inner_text()
            assert "module 4" in table and "i=4" in table
            # the figures arrived as images
            for name in ("multiped-training-dashboard", "multiped-gait-player"):
                for k in (0, 1):  # the healthy run and the fault run
                    box = page.locator(f".{name} img").nth(k).bounding_box()
                    assert box and box["width"] > 300 and box["height"] > 100, (name, k)
            _check_scope_marks(page)
            _check_fault_run(page)
            for d in shots:
                for name in WIDGETS:
                    file = name.removeprefix("multiped-").replace("-", "_") + ".png"
                    page.locator(f".{name}").first.screenshot(path=str(d / file))
                page.locator(".scoped-view").screenshot(path=str(d / "module_view_scopes.png"))
                for name in ("multiped-gait-player", "multiped-training-dashboard"):
                    file = name.removeprefix("multiped-").replace("-", "_") + "_fault.png"
                    page.locator(f".{name}.fault-run").screenshot(path=str(d / file))
        finally:
            browser.close()
    assert (tmp_path / "rule_inspector.png").stat().st_size > 5_000


def _check_scope_marks(page) -> None:
    """The module view of the typed network: every cell coloured by its rule's scope (S
    modules general, L modules 2 and 6 their type's, module 4 its own) and the legend."""
    view = page.locator(".scoped-view")
    view.scroll_into_view_if_needed()  # (JupyterLab does not render cells out of view)
    rows = view.locator("table.mpl-scopes tr")
    assert rows.count() == 5  # the header and the four phases
    for k in range(1, 5):
        kinds = (
            rows.nth(k)
            .locator("td[class^=scope-]")
            .evaluate_all("cells => cells.map(c => c.className)")
        )
        want = ("general", "type", "general", "module", "general", "type")  # modules 1..6
        assert kinds == [f"scope-{w}" for w in want], kinds
    cell = view.locator("td.scope-module").first
    assert cell.inner_text().startswith("M ") and "m/tick" in cell.get_attribute("title")
    colors = {
        kind: view.locator(f"td.scope-{kind}").first.evaluate(
            "c => getComputedStyle(c).backgroundColor"
        )
        for kind in ("general", "type", "module")
    }
    assert len(set(colors.values())) == 3, colors  # three scopes, three colours
    legend = view.locator(".mpl-scope-legend").inner_text()
    for text in ("general rule", "type rule", "module rule", "fallback"):
        assert text in legend, legend
    # the widget talks to the kernel: pick module 2, an L module decided by its type's rule
    view.locator("select").select_option(label="module 2 (L)")
    page.wait_for_function(
        "() => document.querySelector('.scoped-view').innerText.includes('[type L rule]')"
    )
    assert "m/tick" in view.inner_text()


def _check_fault_run(page) -> None:
    """Dashboard, player and inspector of the run where module 4 is reversed after tick 100."""
    dash = page.locator(".multiped-training-dashboard.fault-run")
    dash.scroll_into_view_if_needed()  # (JupyterLab does not render cells out of view)
    status = dash.inner_text()
    assert "faults: reverse:4" in status and "module" in status, status
    player = page.locator(".multiped-gait-player.fault-run")
    player.scroll_into_view_if_needed()
    info = player.inner_text()
    assert "tick 150" in info and "faults now: reverse:4" in info, info
    assert "robot not drawn" not in info  # the replay had the fault
    insp = page.locator(".multiped-rule-inspector.fault-run")
    insp.scroll_into_view_if_needed()
    text = insp.inner_text()
    assert "the robot's faults" in text and "reverse:4 after tick 100" in text, text
    assert "kept apart from its type: module 4" in text
    assert "r (m/tick)" in insp.locator("table").first.inner_text()
    # the widget talks to the kernel: module-specific rules only, module 4's marked faulty
    insp.locator("select").first.select_option("module")
    page.wait_for_function(
        "() => { const t = document.querySelector('.multiped-rule-inspector.fault-run table');"
        " return t && !t.innerText.includes('general\\t'); }"
    )
    table = insp.locator("table").first.inner_text()
    assert "module 4 (faulty)" in table and "(after the fault)" in table, table
