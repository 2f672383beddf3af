"""The batch's HTML report: escaped, complete, and working in a real browser opened from disk."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from .conftest import STUDENTS, ClassBatch

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]


def test_student_written_text_is_escaped(class_batch: ClassBatch) -> None:
    index = (class_batch.out / "report" / "index.html").read_text(encoding="utf-8")
    page = (class_batch.out / "report" / "students" / "107.html").read_text(encoding="utf-8")
    for text in (index, page):
        assert "&lt;i&gt;Mallory&amp;co&lt;i&gt;" in text
        assert "<i>Mallory" not in text


def test_index_has_the_class_figures(class_batch: ClassBatch) -> None:
    index = (class_batch.out / "report" / "index.html").read_text(encoding="utf-8")
    for anchor in ('id="class-table"', 'id="task-table"', 'id="histogram"', 'id="refused"'):
        assert anchor in index
    assert "1 student: <span" in index  # a hint count (reflect_l_n is 107's mistake)
    nested = (class_batch.out / "report" / "students" / "102.html").read_text(encoding="utf-8")
    assert "nested-escape.frag" in nested and "zip-slip" in nested
    compile_page = (class_batch.out / "report" / "students" / "103.html").read_text(encoding="utf-8")
    assert "phong.frag:18" in compile_page


@pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian's chromium is not installed (scripts/system-deps.sh "
                    "installs it; /usr/bin/chromium is missing)")
def test_report_opens_from_disk_in_chromium(class_batch: ClassBatch, tmp_path: Path) -> None:
    sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")
    report = tmp_path / "report"
    shutil.copytree(class_batch.out / "report", report)  # no server, and no path back to the batch
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.goto(report.joinpath("index.html").as_uri())
            rows = page.locator("#class-table tbody tr")
            assert rows.count() == len(STUDENTS)
            page.locator("#class-table th", has_text="score").first.click()  # sort ascending by score
            scores = [float(s) for s in page.locator("#class-table tbody tr td:nth-child(8)").all_inner_texts()]
            assert scores == sorted(scores)
            page.locator("#class-table a", has_text="101").click()
            page.wait_for_load_state("load")
            assert page.url.endswith("/students/101.html")
            images = page.locator("figure img")
            assert images.count() >= 3 * 29 - 10  # student, reference and diff of (nearly) every check
            widths = page.eval_on_selector_all("figure img", "els => els.map(e => e.complete && e.naturalWidth)")
            assert all(w == 96 for w in widths), widths
            kinds = page.eval_on_selector_all("figure:first-of-type img", "els => els.map(e => e.alt)")
            assert kinds[:1] == ["student"]
        finally:
            browser.close()
