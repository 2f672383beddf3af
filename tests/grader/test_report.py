"""The batch's HTML report: escaped, complete, and working in a real browser opened from disk."""

from __future__ import annotations

import shutil
from html.parser import HTMLParser
from pathlib import Path

import pytest

from grader.assignment import Assignment
from grader.batch import BatchResult, Row
from grader.extract import Refusal, Student
from grader.report import student_page, write_report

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


HOSTILE = "<script>alert(1)</script>\"'><img src=x onerror=alert(1)>&amp;"


class _Tags(HTMLParser):
    """Every start tag of a page with its attributes, and its text (entities decoded)."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.text: list[str] = []

    def handle_data(self, data: str) -> None:
        self.text.append(data)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))


def _parse(page: str) -> _Tags:
    parser = _Tags()
    parser.feed(page)
    parser.close()
    return parser


def test_hostile_ids_names_messages_and_hints_are_escaped(assignment: Assignment, tmp_path: Path) -> None:
    task = assignment.tasks[0]
    document = {"status": "graded", "score": 1, "max_score": 3, "bonus_score": 0,
                "messages": [{"severity": "warning", "file": HOSTILE, "line": 3, "text": HOSTILE,
                              "source_line": HOSTILE}],
                "tasks": [{"id": task.id, "title": HOSTILE, "passed": False, "score": 0, "points": 0, "max_points": 1,
                           "messages": [HOSTILE], "hint": {"id": HOSTILE, "text": HOSTILE},
                           "checks": [{"name": HOSTILE, "scene": "sphere", "passed": False, "match": 0.5,
                                       "message": HOSTILE}]}]}
    student = Student(HOSTILE, HOSTILE, tmp_path / "work" / "hostile")
    result = BatchResult(assignment, tmp_path / "out", [Row(student, "0" * 64, document)],
                         [Refusal(HOSTILE, HOSTILE, HOSTILE)], graded=1, cached=0, seconds=0.0)
    index = write_report(result)
    for page in (index.read_text(encoding="utf-8"), student_page(result, result.rows[0])):
        assert HOSTILE not in page
        parsed = _parse(page)
        assert sum(HOSTILE in text for text in parsed.text) >= 3  # shown as text, entities and all
        assert not [attrs for _, attrs in parsed.tags if "onerror" in attrs]
        assert [tag for tag, _ in parsed.tags].count("script") <= 1  # the index's own sort script, nothing more
    hint_titles = [attrs["title"] for tag, attrs in _parse(index.read_text(encoding="utf-8")).tags
                   if tag == "span" and "title" in attrs]
    assert hint_titles == [HOSTILE]  # the attribute holds the text, decoded, and did not break out
