"""Drive one JupyterLab page in Chromium the way a student does, and read back what the student would see.

A student opens a notebook, picks Run ▸ Run All Cells, waits, moves sliders, presses Play. :class:`LabPage` does
exactly that through the DOM (menus, slider handles, buttons) and reads the result two ways: from the DOM (is the
widget drawn? which pixels changed?) and from the notebook model that JupyterLab exposes as ``window.jupyterapp``
(which outputs are errors? is the kernel idle?).
"""
from __future__ import annotations

import base64
import io
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

from PIL import Image, ImageChops

WIDGET_MIME = "application/vnd.jupyter.widget-view+json"

# Text that ipywidgets / JupyterLab put into an output when a widget or output fails to render.
RENDER_FAILURES = (
    "Error displaying widget",          # ipywidgets: view or model could not be created
    "Failed to load model class",       # ipywidgets: front-end extension missing or out of step with the kernel
    "Failed to load view class",
    "Error rendering",                  # JupyterLab: a renderer threw (html, image, latex)
    "Javascript Error",                 # JupyterLab: a JS output raised
    "Traceback (most recent call last)",  # a Python traceback printed to a stream (e.g. by a widget callback)
)

# A matplotlib Figure that reached the page only as its text repr: no image was drawn (no PNG formatter was
# registered for Figure in that kernel, e.g. mfmlab.plotting was never imported and pyplot not used).
FIGURE_AS_TEXT = re.compile(r"^<Figure size \d+x\d+ with \d+ Axes>$")

# ipywidgets' placeholder while a view waits for its model; still there after LOADING_GRACE means it never came.
LOADING = "Loading widget..."
LOADING_GRACE = 5.0  # s

# Console messages of type "error" that are harmless and documented; everything else fails the test. Each entry is
# matched against "console.error: <text> [<source url>]".
CONSOLE_ALLOW = (
    # matplotlib's FuncAnimation.to_jshtml() template links Font Awesome 4.4 from maxcdn for its button icons. This
    # machine has no internet, so that request fails; JupyterLab bundles Font Awesome itself, so the buttons still
    # show their icons and work (artifacts/browser/*animation*.png shows them). Nothing of ours is involved.
    re.compile(r"^console\.error: Failed to load resource: net::ERR_[A-Z_]+ \[https://maxcdn\.bootstrapcdn\.com/"
               r"font-awesome/4\.4\.0/css/font-awesome\.min\.css\]$"),
)

# JS run in the page; `nb` is the notebook panel in JupyterLab's main area.
_JS_NB = "const nb = window.jupyterapp.shell.currentWidget;"

_JS_STATE = _JS_NB + """
  if (!nb || !nb.content || !nb.sessionContext) return null;
  const s = nb.sessionContext.session;
  const cells = nb.content.widgets.filter(c => c.model.type === 'code');
  return {
    path: nb.context.path,
    kernel: s && s.kernel ? s.kernel.name : null,
    status: s && s.kernel ? s.kernel.status : null,
    busy: cells.filter(c => c.model.executionState === 'running').length,
    unrun: cells.filter(c => c.model.executionCount === null).length,
    errors: cells.filter(c => c.model.outputs.toJSON().some(o => o.output_type === 'error')).length,
    code: cells.length,
    dialog: (document.querySelector('.jp-Dialog') || {}).innerText || null,
  };
"""

_JS_ERRORS = _JS_NB + """
  const out = [];
  nb.content.widgets.forEach((c, i) => {
    if (c.model.type !== 'code') return;
    for (const o of c.model.outputs.toJSON())
      if (o.output_type === 'error') out.push(`cell ${i}: ${o.ename}: ${o.evalue}`);
  });
  return out;
"""

_JS_WIDGET_OUTPUTS = _JS_NB + """
  let n = 0;
  nb.content.widgets.forEach(c => {
    if (c.model.type !== 'code') return;
    for (const o of c.model.outputs.toJSON())
      if (o.data && o.data['""" + WIDGET_MIME + """']) n += 1;
  });
  return n;
"""

_JS_IMG_BYTES = """async (img) => {
  if (!img.src) return null;
  const r = await fetch(img.src);
  const b = new Uint8Array(await r.arrayBuffer());
  let s = ''; for (let i = 0; i < b.length; i += 8192) s += String.fromCharCode(...b.subarray(i, i + 8192));
  return btoa(s);
}"""


class KernelTrouble(RuntimeError):
    """The kernel died or JupyterLab opened a dialog (kernel restarting, kernel selection) during a wait."""


@dataclass
class Console:
    """Browser console errors and uncaught page errors collected while a notebook is open."""

    messages: list[str] = field(default_factory=list)

    def on_console(self, msg) -> None:
        if msg.type == "error":
            url = (msg.location or {}).get("url", "")
            self.messages.append(f"console.error: {msg.text} [{url}]")

    def on_pageerror(self, exc) -> None:
        self.messages.append(f"uncaught: {exc}")

    def errors(self) -> list[str]:
        """Messages not on the documented allow-list :data:`CONSOLE_ALLOW`."""
        return [m for m in self.messages if not any(p.search(m) for p in CONSOLE_ALLOW)]

    def clear(self) -> None:
        self.messages.clear()


def changed_pixels(png_a: bytes, png_b: bytes) -> float:
    """Fraction of pixels that differ in any RGB channel between two PNG images (1.0 if their sizes differ)."""
    a = Image.open(io.BytesIO(png_a)).convert("RGB")
    b = Image.open(io.BytesIO(png_b)).convert("RGB")
    if a.size != b.size:
        return 1.0
    r, g, bl = ImageChops.difference(a, b).split()
    changed = ImageChops.lighter(ImageChops.lighter(r, g), bl).point(lambda v: 255 if v else 0)
    return changed.histogram()[255] / (a.size[0] * a.size[1])


class LabPage:
    """One Chromium page showing JupyterLab, reused for every notebook of a run.

    Parameters
    ----------
    page : playwright.sync_api.Page
    server : JupyterLabServer
    shots : Path
        Folder for screenshots (``artifacts/browser/``).
    """

    def __init__(self, page, server, shots: Path) -> None:
        self.page = page
        self.server = server
        self.shots = Path(shots)
        self.shots.mkdir(parents=True, exist_ok=True)
        self.console = Console()
        page.on("console", self.console.on_console)
        page.on("pageerror", self.console.on_pageerror)
        self._loaded = False

    # -- opening and running ---------------------------------------------------------------------------------
    def open(self, path: str, *, timeout: float = 60.0) -> dict:  # s
        """Open notebook ``path`` (relative to the server root) and wait for its kernel to be idle."""
        self.console.clear()
        if not self._loaded:
            self.page.goto(self.server.lab_url(path))
            self.page.wait_for_function("() => window.jupyterapp && window.jupyterapp.started !== undefined",
                                        timeout=timeout * 1000)
            self.page.evaluate("() => window.jupyterapp.restored.then(() => window.jupyterapp.shell.collapseLeft())")
            self._loaded = True
        else:
            self.dismiss_dialogs()  # a dialog an earlier (failed) check left open must not block this one
            self.save_and_close()  # whatever an earlier (perhaps failed) check left open: one kernel at a time
            self.console.clear()
            self.page.evaluate("(p) => window.jupyterapp.commands.execute('docmanager:open', "
                               "{path: p, factory: 'Notebook'})", path)
        state = self.wait_for(lambda s: s is not None and s["path"] == path and s["status"] == "idle",
                              timeout, f"kernel of {path} to start")
        self.page.locator(".jp-Notebook").first.wait_for(state="visible")
        return state

    def dismiss_dialogs(self, *, attempts: int = 5) -> None:
        """Close any open JupyterLab dialog with Escape (its "cancel"/"ok" default), a few times at most."""
        for _ in range(attempts):
            if not self.page.locator(".jp-Dialog").count():
                return
            self.page.keyboard.press("Escape")
            self.page.wait_for_timeout(250)

    def state(self) -> dict | None:
        return self.page.evaluate("() => { " + _JS_STATE + " }")

    def wait_for(self, ok, timeout: float, what: str, *, settle: int = 1) -> dict:  # s
        """Poll :meth:`state` until ``ok(state)`` holds ``settle + 1`` times in a row (0.25 s apart)."""
        deadline = time.monotonic() + timeout
        run = 0
        state = None
        while time.monotonic() < deadline:
            state = self.state()
            if state and state["dialog"]:  # "Kernel Restarting" (it died), "Select Kernel", ...: fail now
                raise KernelTrouble(f"JupyterLab shows a dialog while waiting for {what}: "
                                    f"{' '.join(state['dialog'].split())[:300]}")
            if state and state["status"] in ("dead", "autorestarting"):
                raise KernelTrouble(f"the kernel of {state['path']} is {state['status']} while waiting for {what}")
            run = run + 1 if ok(state) else 0
            if run > settle:
                return state
            time.sleep(0.25)
        raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}; last state {state}")

    def run_all(self, *, timeout: float = 120.0) -> dict:  # s
        """Run ▸ Run All Cells from the menu bar, then wait until every cell ran (or one failed) and all is idle."""
        self.page.locator(".lm-MenuBar-itemLabel", has_text=re.compile(r"^Run$")).click()
        self.page.locator(".lm-Menu-itemLabel", has_text=re.compile(r"^Run All Cells$")).click()
        return self.wait_idle(timeout=timeout, all_run=True)

    def wait_idle(self, *, timeout: float = 60.0, all_run: bool = False) -> dict:  # s
        """Wait until the kernel is idle and no cell runs (and, with ``all_run``, each ran or one failed)."""
        def done(s):
            if not s or s["status"] != "idle" or s["busy"]:
                return False
            return not all_run or s["unrun"] == 0 or s["errors"] > 0
        return self.wait_for(done, timeout, "the kernel to finish", settle=3)

    def save_and_close(self) -> None:
        """Save every open notebook (into the server's temporary copy), shut its kernel down, close every tab."""
        self.page.evaluate("""async () => {
            const app = window.jupyterapp;
            for (const w of Array.from(app.shell.widgets('main'))) {
                if (!w.context || !w.sessionContext) continue;
                try { await w.context.save(); } catch (e) { console.warn('save failed', e); }
                try { await w.sessionContext.shutdown(); } catch (e) { console.warn('shutdown failed', e); }
            }
            await app.commands.execute('application:close-all');
        }""")

    # -- reading what the student sees -----------------------------------------------------------------------
    def error_outputs(self) -> list[str]:
        """Error outputs (``ename: evalue``) of every code cell, from the notebook model."""
        return self.page.evaluate("() => { " + _JS_ERRORS + " }")

    def render_failures(self) -> list[str]:
        """Outputs showing a rendering failure, and widget outputs that were not drawn as widgets."""
        problems = []
        outputs = self.page.locator(".jp-Notebook .jp-OutputArea-output")
        deadline = time.monotonic() + LOADING_GRACE
        while True:  # a widget may still be loading a moment after the kernel went idle
            texts = outputs.all_inner_texts()
            if time.monotonic() > deadline or not any(t.strip() == LOADING for t in texts):
                break
            time.sleep(0.25)
        for i, text in enumerate(texts):
            if FIGURE_AS_TEXT.match(text.strip()):
                problems.append(f"output {i}: a matplotlib figure shown as text {text.strip()!r}, not drawn")
            if text.strip() == LOADING:
                problems.append(f"output {i}: widget stuck at {LOADING!r} for {LOADING_GRACE:.0f} s (no model?)")
            for marker in RENDER_FAILURES:
                if marker in text:
                    problems.append(f"output {i}: {marker!r}: {text.strip()[:200]}")
        n_err = self.page.locator(".jp-Notebook .jupyter-widgets-error-widget").count()
        if n_err:
            problems.append(f"{n_err} ipywidgets error widget(s) shown")
        n_model = self.page.evaluate("() => { " + _JS_WIDGET_OUTPUTS + " }")
        n_drawn = self.page.locator(".jp-Notebook .jp-OutputArea-output:has(> .jupyter-widgets)"
                                    ":not(:has(.jupyter-widgets-error-widget))").count()
        if n_drawn < n_model:
            problems.append(f"{n_model} widget outputs in the notebook but only {n_drawn} drawn as widgets "
                            "(is @jupyter-widgets/jupyterlab-manager loaded?)")
        return problems

    def dialogs(self) -> list[str]:
        """Text of any open JupyterLab dialog (e.g. "Kernel Restarting", "Select Kernel")."""
        return [f"dialog: {t.strip()[:200]}" for t in self.page.locator(".jp-Dialog").all_inner_texts()]

    def problems(self) -> list[str]:
        """Everything a student would call broken: error cells, failed renders, dialogs, console errors."""
        return self.error_outputs() + self.render_failures() + self.dialogs() + self.console.errors()

    # -- widgets ---------------------------------------------------------------------------------------------
    def slider(self, description: str, within=None):
        """The ipywidgets sliders whose description is exactly ``description`` (in ``within``, else the page)."""
        label = self.page.locator("label.widget-label").filter(has_text=re.compile("^" + re.escape(description) + "$"))
        root = within if within is not None else self.page
        return root.locator(".widget-slider").filter(has=label)

    def readout(self, slider) -> str:
        return slider.locator(".widget-readout").inner_text().strip()

    def output_with_slider(self, description: str):
        """The cell outputs (``.jp-OutputArea-output``) that contain the slider called ``description``."""
        outputs = self.page.locator(".jp-Notebook .jp-OutputArea-output")
        return outputs.filter(has=self.slider(description))

    def figure_in(self, output):
        """The ``mfmlab-figure`` image widget inside a cell output."""
        return output.locator("img.mfmlab-figure").first

    def image_bytes(self, img) -> bytes:
        """The encoded bytes the ``<img>`` currently shows (its blob/data URL fetched inside the page)."""
        b64 = img.evaluate(_JS_IMG_BYTES)
        return base64.b64decode(b64) if b64 else b""

    def move_slider(self, slider, key: str = "End", *, presses: int = 1) -> None:
        """Focus the slider handle and press ``key`` (``End``, ``ArrowRight``, ...) as a keyboard user would."""
        handle = slider.locator(".noUi-handle").first
        handle.scroll_into_view_if_needed()
        handle.focus()
        for _ in range(presses):
            handle.press(key)

    def wait_image_change(self, img, before_src: str, *, timeout: float = 60.0) -> str:  # s
        """Wait until ``img``'s src differs from ``before_src`` and the kernel is idle; return the new src."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            src = img.get_attribute("src") or ""
            if src and src != before_src:
                self.wait_idle(timeout=max(deadline - time.monotonic(), 1.0))
                return img.get_attribute("src") or ""
            time.sleep(0.2)
        raise TimeoutError(f"the figure did not redraw within {timeout:.0f} s after the slider moved")

    # -- the 3D animation ------------------------------------------------------------------------------------
    def animations(self):
        """The matplotlib ``to_jshtml`` animations (``div.animation``) in the notebook's outputs."""
        return self.page.locator(".jp-Notebook .jp-OutputArea-output div.animation")

    def animation_frame(self, anim) -> str:
        return anim.locator("img[id^='_anim_img']").get_attribute("src") or ""

    def play_until_frame_changes(self, anim, *, timeout: float = 20.0) -> tuple[str, str]:  # s
        """Go to the first frame, press Play, wait for another frame, press Pause; return (first, later) src."""
        anim.scroll_into_view_if_needed()
        anim.locator("button[title='First frame']").click()
        first = self.animation_frame(anim)
        anim.locator("button[title='Play']").click()
        deadline = time.monotonic() + timeout
        later = first
        while time.monotonic() < deadline and later == first:
            time.sleep(0.2)
            later = self.animation_frame(anim)
        anim.locator("button[title='Pause']").click()
        return first, later

    # -- screenshots -----------------------------------------------------------------------------------------
    def shot_notebook(self, name: str, *, max_height: int = 16000) -> Path:  # px
        """Screenshot of the whole notebook: the window is made tall enough to show every cell, then restored."""
        scroller = ".jp-NotebookPanel:not(.lm-mod-hidden) .jp-WindowedPanel-outer"
        extra = self.page.evaluate("(sel) => { const n = document.querySelector(sel);"
                                   " return n ? n.scrollHeight - n.clientHeight : 0; }", scroller)
        size = self.page.viewport_size
        tall = min(size["height"] + max(int(extra), 0) + 40, max_height)
        self.page.set_viewport_size({"width": size["width"], "height": tall})
        try:
            self.page.evaluate("(sel) => new Promise(r => { const n = document.querySelector(sel);"
                               " if (n) n.scrollTop = 0; requestAnimationFrame(() => requestAnimationFrame(r)); })",
                               scroller)
            return self.shot(name)
        finally:
            self.page.set_viewport_size(size)

    def shot(self, name: str, locator=None) -> Path:
        """Save a screenshot (of ``locator``, else of the window) as ``<shots>/<name>.png``; return the path."""
        path = self.shots / f"{name}.png"
        if locator is None:
            self.page.screenshot(path=str(path))
        else:
            locator.scroll_into_view_if_needed()
            locator.screenshot(path=str(path))
        return path
