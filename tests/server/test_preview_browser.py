"""The live preview (issue 19) in a real browser: Debian's chromium drawing WebGL2 on SwiftShader, against a
real ``shadergrade serve``.  A student types a term and the canvas changes towards the grader's reference, a
typo is marked on its own line, "Submit this" submits exactly the editor's text to the normal result page;
without JavaScript the page is a plain form; and for the reference shader every check situation's
preview matches the grader's own render on most pixels (benchmarks/preview_fidelity.py prints the figures).

One server and one browser for the module (a browser costs seconds to start)."""

from __future__ import annotations

import json
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from benchmarks.preview_fidelity import CHROMIUM_ARGS, WAIT_MS, by_scene, measure, paste, report
from grader.assignment import Assignment
from grader.grade import Grader

from ..conftest import ROOT
from .test_web import CHROMIUM, Server, serve

pytestmark = [
    pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian's chromium is not installed (/usr/bin/chromium)"),
    pytest.mark.timeout(300),
]
sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")

AXE = ROOT / "node_modules" / "axe-core" / "axe.min.js"
PAGE = "/a/exercise4/preview"
FRAGMENT = ".preview-editor[data-stage=fragment] .cm-content"
# Measured (benchmarks/preview_fidelity.py, SwiftShader against llvmpipe at 96 px): at least 99.95% of all
# pixels within the tolerance in every situation of exercise 4, and every situation passes the grader's own
# comparison.  Asserted: the exercise's own min_match, 99.5%, in every situation.
MOST = 0.995


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("data")


@pytest.fixture(scope="module")
def server(data_dir: Path) -> Iterator[Server]:
    with serve(data_dir) as running:
        yield running


@pytest.fixture(scope="module")
def browser(server: Server) -> Iterator[Any]:
    with sync_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            yield chromium
        finally:
            chromium.close()


def _preview(browser: Any, server: Server, **options: Any) -> Any:
    """The demo student's preview page (wait for ``#preview[data-drawn]`` to see it drawn)."""
    context = browser.new_context(base_url=server.url, **{"viewport": {"width": 1366, "height": 900}, **options})
    context.set_default_timeout(WAIT_MS)
    page = context.new_page()
    page.goto(server.link)
    page.goto(PAGE)
    return page


def _canvas(page: Any) -> str:
    return str(page.evaluate("() => document.getElementById('preview-canvas').toDataURL()"))


def _within(page: Any) -> float:
    return float(page.locator("#preview-status").get_attribute("data-within"))


def test_typing_changes_the_canvas_an_error_is_marked_on_its_line_and_submit_sends_the_editor(
        browser: Any, server: Server, assignment: Assignment) -> None:
    page = _preview(browser, server)
    page.wait_for_selector("#preview[data-drawn='0']")  # the ambient term's first check
    starter = assignment.starter_fragment_source
    assert starter is not None and page.locator("#fragment-source").input_value() == starter
    black, before = _canvas(page), _within(page)
    assert before < 90  # the starter writes black; the reference has its ambient term

    page.locator(f"{FRAGMENT} .cm-line", has_text="vec3 color = vec3(0.0);").click()
    page.keyboard.press("End")
    page.keyboard.press("Enter")
    page.keyboard.type("color += k_a * ambient_color;")
    page.wait_for_selector("#preview[data-drawn='0']")
    assert _canvas(page) != black
    assert _within(page) > 99  # the ambient check has every light off: the ambient term is the whole image

    lines = page.locator("#fragment-source").input_value().split("\n")
    typed = lines.index("    color += k_a * ambient_color;") + 1  # (the editor indents by four spaces)
    page.keyboard.press("Enter")
    page.keyboard.type("float broken = ;")
    page.wait_for_selector("#preview-status[data-state=error]")
    assert page.locator(f"{FRAGMENT} .cm-lintRange-error").inner_text().strip() == "float broken = ;"
    assert f"fragment shader, line {typed + 1}:" in page.locator("#preview-errors").inner_text()

    page.keyboard.press("Shift+Home")
    page.keyboard.press("Backspace")  # the typo's text; the line stays, empty
    page.wait_for_selector("#preview[data-drawn='0']")
    sent = page.locator("#fragment-source").input_value()  # what the form sends: the editor's text
    original, now = starter.split("\n"), sent.split("\n")
    at = original.index("    vec3 color = vec3(0.0);") + 1
    assert now[:at] + now[at + 2:] == original and now[at] == "    color += k_a * ambient_color;"
    assert now[at + 1].strip() == ""
    page.get_by_role("button", name="Submit this").click()
    page.wait_for_url("**/results/*")  # the normal result page: the grader's verdict comes there (not waited for)
    stored = page.eval_on_selector_all("pre.source[aria-label='pasted.frag'] span.line", "spans => spans.map("
                                       "s => s.textContent.replace(/\\n$/, ''))")
    assert "\n".join(stored).rstrip("\n") == sent.rstrip("\n")
    assert page.locator("#status").get_attribute("data-status") in ("queued", "running", "graded")
    page.context.close()


def test_without_javascript_the_page_is_a_plain_form_with_the_sources(browser: Any, server: Server) -> None:
    page = _preview(browser, server, java_script_enabled=False)
    assert page.locator("#preview").is_hidden()
    assert page.get_by_label("Fragment shader").is_visible()
    assert "void main()" in page.get_by_label("Vertex shader").input_value()
    assert page.get_by_role("button", name="Submit this").is_visible()
    assert "This is a preview, not a grade" in page.locator("#preview-note").inner_text()
    page.context.close()


def test_the_reference_shader_previews_like_the_graders_render_on_every_scene(
        browser: Any, server: Server, assignment: Assignment, grader: Grader) -> None:
    page = _preview(browser, server)
    page.wait_for_selector("#preview[data-drawn]")
    rows = measure(page, assignment, grader, one_per_scene=True)  # the benchmark measures every situation
    page.context.close()
    assert set(by_scene(rows)) == {s.name for s in assignment.scenes}
    print(report(rows))
    assert [r for r in rows if r.within < MOST] == []
    assert [r for r in rows if not r.passed] == []


def test_a_reference_image_is_rendered_once_and_kept_on_disk(server: Server, data_dir: Path,
                                                               assignment: Assignment) -> None:
    with urllib.request.urlopen(f"{server.url}/api/v1/assignments/exercise4/preview", timeout=30) as answer:
        data = json.load(answer)
    assert data["version"] == assignment.version
    address = data["tasks"][1]["checks"][0]["reference"]
    images = []
    for _ in range(2):
        with urllib.request.urlopen(f"{server.url}{address}", timeout=30) as answer:
            assert answer.headers["Content-Type"] == "image/png"
            images.append(answer.read())
    kept = data_dir / "preview" / "exercise4" / assignment.version / f"{assignment.tasks[1].id}-01.png"
    assert images[0] == images[1] == kept.read_bytes()


DESKTOP_ONLY = """#version 330 core
in vec3 v_position;
in vec3 v_normal;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform float shininess = 32.0;
layout(location = 0) out vec4 outColor;
void main() {
    vec3 color = k_a * ambient_color * 1;
    outColor = vec4(color, 1.0);
}
"""


def test_what_glsl_es_lacks_is_translated_or_named_and_submit_stays(browser: Any, server: Server) -> None:
    page = _preview(browser, server)
    page.wait_for_selector("#preview[data-drawn='0']")
    paste(page, "fragment", DESKTOP_ONLY)  # an implicit int -> float conversion and a uniform's initialiser
    page.wait_for_selector("#preview[data-drawn='0']")
    assert _within(page) > 99
    assert "integer constants were drawn as floats" in page.locator("#preview-errors").inner_text()

    # Interface blocks (LearnOpenGL's VS_OUT) in both stages.
    paste(page, "vertex", page.locator("#vertex-source").input_value().replace(
        "out vec3 v_position;\nout vec3 v_normal;", "out VS_OUT {\n    vec3 v_position;\n    vec3 v_normal;\n} vs_out;")
        .replace("    v_position =", "    vs_out.v_position =").replace("    v_normal =", "    vs_out.v_normal ="))
    paste(page, "fragment", DESKTOP_ONLY.replace("in vec3 v_position;\nin vec3 v_normal;",
                                                 "in VS_OUT { vec3 v_position; vec3 v_normal; } fs_in;"))
    page.wait_for_selector("#preview[data-drawn='0']")
    assert _within(page) > 99
    assert "interface blocks were drawn as plain variables" in page.locator("#preview-errors").inner_text()

    paste(page, "fragment", DESKTOP_ONLY.replace("in vec3 v_normal;", "noperspective in vec3 v_normal;"))
    page.wait_for_selector("#preview-status[data-state=error]")
    assert "fragment shader, line 3: `noperspective` interpolation cannot be previewed" in \
        page.locator("#preview-errors li.preview-unsupported").inner_text()
    assert page.get_by_role("button", name="Submit this").is_enabled()
    page.context.close()


def test_the_page_passes_axe_and_has_no_page_scroll_at_both_widths(browser: Any, server: Server) -> None:
    page = _preview(browser, server, bypass_csp=True)  # (to inject axe-core)
    page.wait_for_selector("#preview[data-drawn='0']")
    page.add_script_tag(content=AXE.read_text())
    for viewport in ({"width": 1366, "height": 768}, {"width": 390, "height": 844}):
        page.set_viewport_size(viewport)
        found = page.evaluate("async () => (await axe.run(document, {resultTypes: ['violations']})).violations")
        assert [f"{v['impact']} {v['id']}: {v['nodes'][0]['target']}" for v in found
                if v["impact"] in ("critical", "serious")] == []
        assert page.evaluate("() => document.documentElement.scrollWidth <= window.innerWidth")
    page.context.close()
