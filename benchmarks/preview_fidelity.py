"""How closely the live preview (WebGL2 in Chromium) reproduces the grader's reference renders.

Run: .venv/bin/python benchmarks/preview_fidelity.py [--assignment exercise4]

Starts a real ``shadergrade serve`` and Debian's chromium (WebGL2 through SwiftShader), opens the preview
page as the demo student, pastes the assignment's first reference program (vertex and fragment shader)
into the editors, and for every check situation of every task reads the canvas back and compares it with
the grader's own render of that reference program in that situation (rendered here, in float, on the
grader's renderer).  Printed per situation and per scene: the share of all pixels whose every channel is
within the manifest's ``pixel_tolerance``, the grader's own match (its object and edge masks, ±edge_radius
near silhouettes: grader.compare), whether that comparison would pass, and how many pixels beyond the
tolerance lie outside the silhouette band.  Figures, not timings: nothing
here is timed.
"""

from __future__ import annotations

import argparse
import base64
import importlib
import io
import sys
import tempfile
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image as PILImage

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # this tree's grader and server, whichever is installed
from grader.assignment import Assignment, find_assignment, load_assignment  # noqa: E402
from grader.compare import compare  # noqa: E402
from grader.glsl import with_defines  # noqa: E402
from grader.grade import Grader  # noqa: E402

CHROMIUM = Path("/usr/bin/chromium")
# Chromium's headless mode draws WebGL2 on SwiftShader (ANGLE over Vulkan); the flag allows it explicitly.
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-background-networking", "--enable-unsafe-swiftshader"]
WAIT_MS = 30_000


@dataclass(frozen=True)
class Fidelity:
    """One check situation: the preview's pixels against the grader's reference render."""

    task: str
    check: str
    scene: str
    within: float     # share of all pixels with every channel within the tolerance
    match: float      # the grader's own match (object and silhouette band, edge allowance)
    passed: bool      # whether the grader's comparison would pass
    off_edge: int     # pixels beyond the tolerance outside the silhouette band (where rounding is no excuse)


def paste(page: Any, stage: str, text: str) -> None:
    """Replace an editor's whole text as a paste does (select all, then a paste event with the text)."""
    content = page.locator(f".preview-editor[data-stage={stage}] .cm-content")
    content.click()
    page.keyboard.press("Control+a")
    content.evaluate("""(el, text) => { const data = new DataTransfer(); data.setData("text/plain", text);
        el.dispatchEvent(new ClipboardEvent("paste", { clipboardData: data, bubbles: true, cancelable: true })); }""",
                     text)


def canvas_pixels(page: Any) -> np.ndarray[Any, np.dtype[np.float32]]:
    """The preview canvas as the page shows it (its PNG, lossless): RGB floats on [0, 1], top row first."""
    url = str(page.evaluate("() => document.getElementById('preview-canvas').toDataURL('image/png')"))
    with PILImage.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))) as png:
        return (np.asarray(png.convert("RGB"), dtype=np.float32) / 255.0).astype(np.float32)


def measure(page: Any, assignment: Assignment, grader: Grader, one_per_scene: bool = False) -> list[Fidelity]:
    """Every check situation of the open preview page (or the first of each scene), drawn with the first
    reference program."""
    program = assignment.program(assignment.tasks[0].references[0])
    paste(page, "vertex", with_defines(program.vertex_source, program.vertex_defines))
    paste(page, "fragment", with_defines(program.fragment_source, program.defines))
    situations = [(task, check) for task in assignment.tasks for check in task.checks]
    out: list[Fidelity] = []
    for index, (task, check) in enumerate(situations):
        if one_per_scene and check.scene.name in {r.scene for r in out}:
            continue
        page.locator("#situation").select_option(str(index))
        page.wait_for_selector(f"#preview[data-drawn='{index}']", timeout=WAIT_MS)
        mine = canvas_pixels(page)
        reference = grader.reference_image(program.id, check)
        close = np.abs(mine - reference).max(axis=2) <= assignment.compare.pixel_tolerance
        geometry = grader.geometry(check.scene)
        verdict = compare(mine, reference, geometry, assignment.compare)
        out.append(Fidelity(task.id, check.name, check.scene.name, float(close.mean()), verdict.match,
                            verdict.passed, int((~close & ~geometry.edges).sum())))
    return out


def corpus_compiles(page: Any, folder: Path, starter_vertex: str) -> list[tuple[str, str, str]]:
    """Each case of a corpus folder (its first fragment shader, with the vertex shader of the same name, or
    the case's only one, or else the starter's) pasted into the editors: (case, "drawn" or "error", the
    first message)."""
    out = []
    for case in sorted(p for p in folder.iterdir() if p.is_dir()):
        fragments = sorted(case.glob("*.frag"))
        if not fragments:
            continue
        vertices = sorted(case.glob("*.vert"))
        named = fragments[0].with_suffix(".vert")
        vertex = named if named.is_file() else vertices[0] if len(vertices) == 1 else None
        paste(page, "vertex", vertex.read_text() if vertex is not None else starter_vertex)
        paste(page, "fragment", fragments[0].read_text())
        page.wait_for_selector("#preview-status:not([data-state=pending])", timeout=WAIT_MS)
        state = str(page.locator("#preview-status").get_attribute("data-state"))
        first = page.locator("#preview-errors li")
        out.append((case.name, state, first.first.inner_text() if first.count() else ""))
    return out


def by_scene(rows: list[Fidelity]) -> dict[str, list[Fidelity]]:
    """The rows grouped by scene, in the order scenes first appear."""
    groups: dict[str, list[Fidelity]] = defaultdict(list)
    for row in rows:
        groups[row.scene].append(row)
    return dict(groups)


def report(rows: list[Fidelity]) -> str:
    """The figures as a table: each situation, then each scene's lowest and mean share."""
    lines = [f"{'task':<12} {'scene':<10} {'within':>7} {'match':>7} {'pass':>5} {'off-edge':>8}  check"]
    for r in rows:
        lines.append(f"{r.task:<12} {r.scene:<10} {100 * r.within:6.2f}% {100 * r.match:6.2f}% "
                     f"{'yes' if r.passed else 'NO':>5} {r.off_edge:>8}  {r.check}")
    lines.append("")
    lines.append(f"{'scene':<10} {'checks':>6} {'within: min':>12} {'mean':>7} {'match: min':>11} {'passed':>7}")
    for scene, group in by_scene(rows).items():
        within = [r.within for r in group]
        match = [r.match for r in group]
        lines.append(f"{scene:<10} {len(group):>6} {100 * min(within):11.2f}% {100 * float(np.mean(within)):6.2f}% "
                     f"{100 * min(match):10.2f}% {sum(r.passed for r in group):>4}/{len(group)}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--assignment", default="exercise4", help="a built-in assignment id or a folder")
    parser.add_argument("--corpus", type=Path, help="also paste every case of this corpus folder (e.g. "
                        "tests/corpus/correct) and count those the browser compiles")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    # The test suite's `shadergrade serve` starter (a free port, the demo student's link); imported by name so
    # that the type check of benchmarks/ does not take in the tests.
    serve = importlib.import_module("tests.server.test_web").serve

    assignment = load_assignment(find_assignment(args.assignment))
    grader = Grader(assignment, hints=False)
    with tempfile.TemporaryDirectory() as data, serve(Path(data)) as server, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        page = browser.new_context(base_url=server.url).new_page()
        page.goto(server.link)
        page.goto(f"/a/{assignment.id}/preview")
        page.wait_for_selector("#preview[data-drawn]", timeout=WAIT_MS)
        renderer = page.evaluate("""() => { const gl = document.createElement("canvas").getContext("webgl2");
            const info = gl.getExtension("WEBGL_debug_renderer_info");
            return gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER); }""")
        rows = measure(page, assignment, grader)
        compiled = corpus_compiles(page, args.corpus, assignment.starter_vertex_source) if args.corpus else []
        browser.close()
    print(f"preview: {renderer}")
    print(f"grader:  {grader.gl.info.describe()}")
    print(f"tolerance {assignment.compare.pixel_tolerance} per channel, {assignment.compare.size} px square\n")
    print(report(rows))
    if args.corpus:
        failed = [c for c in compiled if c[1] != "drawn"]
        print(f"\n{args.corpus}: {len(compiled) - len(failed)} of {len(compiled)} cases compile and draw here")
        for name, state, text in failed:
            print(f"  {name}: {state}: {text}")
    grader.close()


if __name__ == "__main__":
    main()
