"""``shadergrade batch`` on a class download built from the corpus (one run shared by the module)."""

from __future__ import annotations

import csv
import io
import json
import shutil
import stat
import zipfile
from pathlib import Path

from .conftest import FIXTURES, STUDENTS, ClassBatch, read_outputs, run_cli


def test_every_output_is_written(class_batch: ClassBatch) -> None:
    out = class_batch.out
    for name in ("grades.csv", "results.jsonl", "refused.csv", "report/index.html", "moodle-worksheet.csv",
                 "canvas-gradebook.csv"):
        assert (out / name).is_file(), name
    for sid in STUDENTS:
        assert (out / "report" / "students" / f"{sid}.html").is_file()
    assert (out / "report" / "students" / "101" / "img" / "ambient" / "01-diff.png").is_file()


def test_students_are_identified_and_one_broken_submission_stops_nothing(class_batch: ClassBatch) -> None:
    assert [row["student"] for row in class_batch.grades] == list(STUDENTS)
    for row in class_batch.grades:
        prefix, _, status = STUDENTS[row["student"]]
        assert row["status"] == status, row
        assert row["name"] == prefix.split("_")[0]
    assert class_batch.results["104"]["result"]["messages"][0]["text"].endswith("the submission is empty")


def test_grades_csv_matches_the_result_documents(class_batch: ClassBatch) -> None:
    for row in class_batch.grades:
        line = class_batch.results[row["student"]]
        assert set(line) == {"student", "name", "result"}
        doc = line["result"]
        assert [float(row[t["id"]]) for t in doc["tasks"]] == [t["points"] for t in doc["tasks"]]
        assert (float(row["score"]), float(row["bonus"]), row["status"]) == (
            doc["score"], doc["bonus_score"], doc["status"])


def test_results_are_what_grade_json_gives(class_batch: ClassBatch) -> None:
    for sid in ("101", "102"):  # a correct submission and a broken one that came as a nested zip
        proc = run_cli("grade", "--json", class_batch.out / "submissions" / sid)
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout) == class_batch.results[sid]["result"]
    doc = class_batch.results["102"]["result"]
    assert {t["id"]: t["passed"] for t in doc["tasks"]}["diffuse"] is False


def test_hostile_entries_are_refused_reported_and_nothing_escapes(class_batch: ClassBatch) -> None:
    refused = list(csv.DictReader(io.StringIO((class_batch.out / "refused.csv").read_text(encoding="utf-8"))))
    reasons = {row["entry"]: row["reason"] for row in refused}
    assert "zip-slip" in reasons["../escape.frag"]
    assert reasons["/etc/absolute.frag"] == "absolute path"
    assert reasons["Zed Link_108_assignsubmission_file_/phong.frag"] == "symbolic link"
    assert "zip bomb" in reasons["Bo Mb_109_assignsubmission_file_/phong.frag"]
    assert any("undecodable" in reason for reason in reasons.values())
    nested = next(row for row in refused if row["entry"].endswith("!../../../nested-escape.frag"))
    assert nested["student"] == "102" and "zip-slip" in nested["reason"]
    root = class_batch.out.parent
    assert sorted(p.name for p in root.iterdir()) == ["out"]
    assert not any(p.is_symlink() for p in class_batch.out.rglob("*"))
    assert not list(class_batch.out.rglob("*escape*")) and not list(class_batch.out.rglob("absolute.frag"))
    index = (class_batch.out / "report" / "index.html").read_text(encoding="utf-8")
    assert "../escape.frag" in index and "symbolic link" in index
    assert "refused 6 entries" in class_batch.process.stdout


def test_progress_and_summary(class_batch: ClassBatch) -> None:
    assert "grading [" in class_batch.process.stderr and "/s" in class_batch.process.stderr
    assert f"{len(STUDENTS)} submissions of exercise4" in class_batch.process.stdout
    assert "graded 4" in class_batch.process.stdout


def test_moodle_worksheet_is_filled_by_participant_id(class_batch: ClassBatch) -> None:
    raw = (class_batch.out / "moodle-worksheet.csv").read_bytes()
    assert raw.startswith(b"\xef\xbb\xbf")  # kept, as Moodle exported it
    rows = {r["Identifier"]: r for r in csv.DictReader(io.StringIO(raw.decode("utf-8-sig")))}
    original = {r["Identifier"]: r for r in csv.DictReader(
        io.StringIO((FIXTURES / "moodle_worksheet.csv").read_text(encoding="utf-8-sig")))}
    for sid in ("101", "102", "103"):
        doc = class_batch.results[sid]["result"]
        row = rows[f"Participant {sid}"]
        assert float(row["Grade"]) == round(min(doc["score"] / doc["max_score"] * 100, 100), 2)
        assert row["Feedback comments"].startswith(f"Score {doc['score']:g} / 3")
        assert {k: v for k, v in row.items() if k not in ("Grade", "Feedback comments")} == {
            k: v for k, v in original[f"Participant {sid}"].items() if k not in ("Grade", "Feedback comments")}
    assert "phong.frag:18" in rows["Participant 103"]["Feedback comments"]
    assert rows["Participant 999"] == original["Participant 999"]
    assert "not matched: worksheet row 'Participant 999': no submission" in class_batch.process.stdout
    assert "not matched: student 107" in class_batch.process.stdout


def test_canvas_gradebook_column_is_filled_by_user_id(class_batch: ClassBatch) -> None:
    text = (class_batch.out / "canvas-gradebook.csv").read_text(encoding="utf-8")
    rows = list(csv.reader(io.StringIO(text)))
    original = list(csv.reader(io.StringIO((FIXTURES / "canvas_gradebook.csv").read_text(encoding="utf-8"))))
    assert rows[0] == original[0] and rows[1] == original[1]  # header and Points Possible untouched
    doc = class_batch.results["201"]["result"]
    assert rows[2][6] == f"{round(doc['score'] * 30 / 3, 2):g}" and doc["score"] >= 3
    assert rows[2][:6] == original[2][:6] and rows[2][7:] == original[2][7:]
    assert rows[3] == original[3]
    assert "gradebook row 'Student, Test' (ID 777): no submission" in class_batch.process.stdout


def test_a_rerun_grades_nothing_and_gives_identical_files(class_batch: ClassBatch, class_zip: Path,
                                                          tmp_path: Path) -> None:
    out = tmp_path / "out"
    shutil.copytree(class_batch.out, out)
    proc = run_cli("batch", class_zip, "--out", out, "--no-report")
    assert proc.returncode == 0, proc.stderr
    assert "0 graded now, 7 from the cache" in proc.stdout
    for name in ("grades.csv", "results.jsonl", "refused.csv"):
        assert (out / name).read_bytes() == (class_batch.out / name).read_bytes(), name


def test_a_late_submission_is_the_only_one_graded(class_batch: ClassBatch, class_zip: Path, tmp_path: Path) -> None:
    source = tmp_path / "class"
    with zipfile.ZipFile(class_zip) as archive:  # the safe part of the download, as a folder
        for info in archive.infolist():
            if "assignsubmission" in info.filename and not info.filename.startswith(("Zed", "Bo Mb")):
                archive.extract(info, source)
    late = source / "Lu Late_110_assignsubmission_file_"
    late.mkdir()
    correct = FIXTURES.parent.parent / "corpus" / "correct" / "lone_fragment" / "phong.frag"
    (late / "phong.frag").write_text(correct.read_text() + "\n// handed in late\n")
    out = tmp_path / "out"
    shutil.copytree(class_batch.out, out)
    proc = run_cli("batch", source, "--out", out, "--no-report", "--jobs", "1")
    assert proc.returncode == 0, proc.stderr
    assert "1 graded now, 6 from the cache" in proc.stdout
    grades, results = read_outputs(out)
    assert [row["student"] for row in grades] == ["101", "102", "103", "104", "105", "107", "110"]
    assert results["110"]["result"]["tasks"] == results["101"]["result"]["tasks"]
    assert results["107"]["result"] == class_batch.results["107"]["result"]  # from the cache


def test_id_pattern_overrides_the_student_id(tmp_path: Path) -> None:
    source = tmp_path / "class"
    (source / "lab1-s1234567-final").mkdir(parents=True)
    (source / "lab1-s1234567-final" / "notes.txt").write_text("no shader")
    proc = run_cli("batch", source, "--out", tmp_path / "out", "--no-report", r"--id-pattern=-(?P<id>s\d{7})-")
    assert proc.returncode == 0, proc.stderr
    grades, _ = read_outputs(tmp_path / "out")
    assert [(g["student"], g["status"]) for g in grades] == [("s1234567", "invalid_submission")]


def test_help_has_examples() -> None:
    for command in (["batch"], ["gradescope"], ["gradescope", "package"], ["gradescope", "run"],
                    ["assignment", "validate"], ["grade"]):
        proc = run_cli(*command, "--help")
        assert proc.returncode == 0 and "examples:" in proc.stdout, command


def test_cells_a_spreadsheet_would_run_as_formulas_are_neutralised(tmp_path: Path) -> None:
    download = tmp_path / "class.zip"
    with zipfile.ZipFile(download, "w") as archive:
        archive.writestr("=1+2_301_assignsubmission_file_/", b"")  # empty folders: not gradable, no rendering
        archive.writestr("\t=3+4_302_assignsubmission_file_/", b"")  # refused (control characters): refused.csv
        archive.writestr(" @SUM(1)_303_assignsubmission_file_/", b"")
        link = zipfile.ZipInfo("-5+6_304_assignsubmission_file_/phong.frag")
        link.external_attr = (stat.S_IFLNK | 0o777) << 16
        archive.writestr(link, "/etc/passwd")
    out = tmp_path / "out"
    proc = run_cli("batch", download, "--assignment", "exercise4", "--out", out)
    assert proc.returncode in (0, 1), proc.stderr
    grades, _ = read_outputs(out)
    assert {row["student"]: row["name"] for row in grades} == {"301": "'=1+2", "303": "' @SUM(1)"}
    refused = list(csv.DictReader(io.StringIO((out / "refused.csv").read_text(encoding="utf-8"), newline="")))
    assert sorted(row["entry"] for row in refused) == [
        "'\t=3+4_302_assignsubmission_file_/", "'-5+6_304_assignsubmission_file_/phong.frag"]
