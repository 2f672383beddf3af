"""Mutation testing of the checks: the operators, the analysis, and the checked-in lists that must be killed.

- Every checked-in mutant of every built-in assignment (``mutants.toml`` beside its manifest) fails the
  tasks it names; a known survivor of today's checks (``survives = "why"``) is a strict xfail, so the
  test fails once better checks kill it and the line can go.  (That every variant of every catalogued
  mistake fails the tasks its mistake names is ``assignment validate``'s: ``test_validate.py``.)
- Random situations stay inside each quantity's declared range.

Everything is graded with the session's graders (one per assignment); no assertion depends on time.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest

from grader.assignment import Assignment, builtin_assignments_dir, find_assignment, load_assignment
from grader.errors import AssignmentError
from grader.mutants import MUTANTS_FILE, Analysis, load_mutant_file, mutants_of
from grader.mutate import OPERATORS, Context, Mutant, ProgramText, Unit, flatten, generate, tokenize

from ..conftest import ROOT, Graders
from .conftest import run_cli

BUILTIN = load_assignment(find_assignment("exercise4"))
CHECKED_IN = load_mutant_file(BUILTIN.root / MUTANTS_FILE, BUILTIN)
ASSIGNMENTS = [load_assignment(p.parent) for p in sorted(builtin_assignments_dir().glob("*/assignment.toml"))]


def _ascii(name: str) -> str:
    return name.translate(str.maketrans({"²": "2", "·": ".", "|": ""})).encode("ascii", "replace").decode()


def _checked_in() -> Iterator[object]:
    for assignment in ASSIGNMENTS:
        if not (assignment.root / MUTANTS_FILE).is_file():
            continue
        for mutant in load_mutant_file(assignment.root / MUTANTS_FILE, assignment):
            marks = [pytest.mark.xfail(strict=True, reason=mutant.survives)] if mutant.survives else []
            yield pytest.param(assignment.id, mutant, marks=marks, id=f"{assignment.id}/{_ascii(mutant.name)}")


class Analyses:
    """One Analysis per assignment id, on the session's grader of that assignment."""

    def __init__(self, graders: Graders) -> None:
        self.graders = graders
        self.made: dict[str, Analysis] = {}

    def __call__(self, assignment_id: str) -> Analysis:
        if assignment_id not in self.made:
            self.made[assignment_id] = Analysis(self.graders(assignment_id), situations=12)
        return self.made[assignment_id]


@pytest.fixture(scope="module")
def analyses(graders: Graders) -> Iterator[Analyses]:
    made = Analyses(graders)
    yield made
    for analysis in made.made.values():
        analysis.close()


@pytest.fixture(scope="module")
def analysis(analyses: Analyses) -> Analysis:
    return analyses("exercise4")


# --- the checked-in lists that must be killed ----------------------------------------------------------


@pytest.mark.parametrize(("assignment_id", "mutant"), list(_checked_in()))
def test_a_checked_in_mutant_is_killed(analyses: Analyses, assignment_id: str, mutant: Mutant) -> None:
    result = analyses(assignment_id).run(mutant)
    assert result.status != "stillborn", result.message
    missing = set(mutant.kills) - result.failed_tasks
    margins = {t.id: t.margin for t in result.tasks}
    assert not missing, f"{mutant.name!r} survives {sorted(missing)} (margins {margins})"


def test_the_checked_in_list_is_small_and_named() -> None:
    assert 10 <= len(CHECKED_IN) <= 40
    assert len({m.name for m in CHECKED_IN}) == len(CHECKED_IN)
    assert all(m.kills for m in CHECKED_IN)


# --- operators (no GL) -------------------------------------------------------------------------------

SNIPPET_FRAG = """#version 330 core
in vec3 v_pos;
in vec3 v_n;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform float shininess;
out vec4 colour;
void main() {
    vec3 N = normalize(v_n);
    vec3 E = normalize(-v_pos);
    vec3 R = reflect(-light_dir, N);
    float r = length(v_pos);
    float lobe = pow(max(dot(R, E), 0.0), shininess);
    colour = vec4(k_d * max(dot(N, light_dir), 0.0) * light_color / (r * r) + lobe, 1.0);
}
"""

SNIPPET_VERT = """#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matMVP;
out vec3 v_pos;
out vec3 v_n;
void main() {
    v_pos = pos;
    v_n = normal;
    gl_Position = matMVP * vec4(pos, 1.0);
}
"""


def _snippet() -> ProgramText:
    return ProgramText("snippet", Unit("s.vert", "vertex", SNIPPET_VERT, tuple(tokenize(SNIPPET_VERT))),
                       Unit("s.frag", "fragment", SNIPPET_FRAG, tuple(tokenize(SNIPPET_FRAG))))


def _rewrites(operator: str) -> set[str]:
    return {m.after for m in generate([_snippet()], Context(BUILTIN), [operator])}


def test_flatten_resolves_switches_and_keeps_line_numbers() -> None:
    text = "a\n#ifdef X\nb\n#elif defined(Y) && !defined(Z)\nc\n#else\nd\n#endif\n#if 0\ne\n#endif\nf"
    assert flatten(text, ["X"]).split("\n") == ["a", "", "b", "", "", "", "", "", "", "", "", "f"]
    assert flatten(text, ["Y"]).split("\n")[4] == "c"
    assert flatten(text, ["Y", "Z"]).split("\n")[6] == "d"
    assert flatten(text, []).count("\n") == text.count("\n")


def test_the_operators_rewrite_general_glsl() -> None:
    assert "float lobe = pow(max(dot(R, E), 0.0), shininess + 1.0);" in _rewrites("exponent")
    assert "vec3 R = reflect(light_dir, N);" in _rewrites("negate")
    assert "vec3 R = reflect(N, -light_dir);" in _rewrites("swap")
    assert "vec3 N = (v_n);" in _rewrites("drop_call")
    assert "float lobe = pow(abs(dot(R, E)), shininess);" in _rewrites("clamp_form")
    distance = _rewrites("distance_power")
    assert any("/ (r)" in a for a in distance) and any("max(r * r, 1.0)" in a for a in distance)
    assert any("((dot(N, light_dir) + 0.1) / 1.1)" in a for a in _rewrites("wrap"))
    assert "float lobe = pow(max(dot(R, E), 0.0), 32.0);" in _rewrites("hard_code")
    assert any(a.startswith("colour = vec4(max(dot(N, light_dir), 0.0)") for a in _rewrites("drop_factor"))
    assert any("light_color + lobe" in a for a in _rewrites("drop_divisor"))
    assert "vec3 N = mut_N;" in _rewrites("to_vertex") and "vec3 E = mut_E;" in _rewrites("to_vertex")
    # a local computed from other locals stays in the fragment shader
    assert not any("mut_R" in a for a in _rewrites("to_vertex"))


def test_a_term_moved_to_the_vertex_stage_is_declared_and_written_there() -> None:
    moved = next(m for m in generate([_snippet()], Context(BUILTIN), ["to_vertex"]) if m.after == "vec3 N = mut_N;")
    sources = moved.sources(_snippet())
    assert "in vec3 mut_N;" in sources["s.frag"]
    assert "out vec3 mut_N;" in sources["s.vert"] and "mut_N = normalize(v_n);" in sources["s.vert"]


def test_mutants_name_operator_file_and_line_and_keep_their_ids_under_a_filter() -> None:
    everything = mutants_of(BUILTIN)
    assert {m.operator for m in everything} == set(OPERATORS)
    assert len({m.id for m in everything}) == len(everything)
    wrap = mutants_of(BUILTIN, operators=["wrap"])
    assert wrap and {m.id for m in wrap} <= {m.id for m in everything if m.operator == "wrap"}
    reference = (BUILTIN.root / "reference.frag").read_text(encoding="utf-8").split("\n")
    for m in everything:
        if m.file == "reference.frag" and m.before:
            assert m.before in reference[m.line - 1], m


def test_a_checked_in_find_must_occur_once(tmp_path: Path) -> None:
    path = tmp_path / MUTANTS_FILE
    path.write_text('[[mutants]]\nname = "x"\nfind = "dot("\nreplace = "dot(-"\nkills = ["diffuse"]\n',
                    encoding="utf-8")
    with pytest.raises(AssignmentError, match=r"mutants\[0\]\.find: found \d+ times"):
        load_mutant_file(path, BUILTIN)


# --- the analysis (GL) ---------------------------------------------------------------------------------


def _generated(*afters: str) -> list[Mutant]:
    chosen = {m.after: m for m in mutants_of(BUILTIN, ["phong"]) if m.after in afters}
    assert len(chosen) == len(afters), list(chosen)
    return [chosen[a] for a in afters]


def test_killed_equivalent_and_stillborn_mutants_are_told_apart(analysis: Analysis) -> None:
    wrong_sign, alpha, no_model = _generated("float diffuse = (dot(N, L));", "frag_color = vec4(color, 0.9);",
                                             "vec4 world = matGeo;")
    killed = analysis.run(wrong_sign)
    assert killed.status == "killed" and "diffuse" in killed.failed_tasks
    diffuse = next(t for t in killed.tasks if t.id == "diffuse")
    assert diffuse.margin is not None and diffuse.margin > 4, diffuse  # unclamped N·L: a clear kill
    assert diffuse.worst is not None and not diffuse.worst.passed
    assert all(t.margin is not None and t.margin < 1 for t in killed.tasks if not t.killed)
    equivalent = analysis.run(alpha)  # the alpha channel is not graded
    assert equivalent.status == "equivalent" and equivalent.largest_difference == 0.0
    stillborn = analysis.run(no_model)
    assert stillborn.status == "stillborn" and stillborn.message and "starter.vert:14" in stillborn.message


@pytest.mark.parametrize("assignment", ASSIGNMENTS, ids=lambda a: a.id)
def test_the_unmutated_programs_pass_what_they_are_references_of(analyses: Analyses, assignment: Assignment) -> None:
    analysis = analyses(assignment.id)
    for program in analysis.assignment.programs:
        expected = {t.id for t in analysis.assignment.tasks if program.id in t.references}
        assert expected <= analysis.passing(program.id), program.id


@pytest.mark.parametrize("assignment", ASSIGNMENTS, ids=lambda a: a.id)
def test_random_situations_stay_inside_the_declared_ranges(graders: Graders, assignment: Assignment) -> None:
    grader = graders(assignment.id)
    situations = Analysis(grader, situations=64, seed=3).random_situations()
    ranged = {q.id: q.range for q in grader.assignment.quantities if q.range is not None}
    if assignment.id == "exercise5":  # its cone cosines must stay cosines
        assert ranged["spot_inner"] == ranged["spot_outer"] == (-1.0, 1.0)
    for check in situations:
        for qid, value in check.uniforms:
            if qid in ranged:
                low, high = ranged[qid]
                assert all(low <= v <= high for v in value), (check.name, qid, value)


# --- the command line -------------------------------------------------------------------------------------


def test_the_command_lists_mutants_without_grading() -> None:
    proc = run_cli("assignment", "mutants", "exercise4", "--list", "--operator", "to_vertex")
    assert proc.returncode == 0, proc.stderr
    assert "to_vertex reference.frag:" in proc.stdout and proc.stdout.rstrip().endswith("3 mutants")


def test_the_command_reports_survivors_as_json_and_fails_on_them(tmp_path: Path) -> None:
    listed = tmp_path / "listed.toml"
    listed.write_text('[[mutants]]\nname = "blinn doubled"\nprogram = "blinn"\n'
                      'find = "pow(max(dot(N, H), 0.0), shininess)"\n'
                      'replace = "pow(max(dot(N, H), 0.0), shininess * 2.0)"\nkills = ["blinn_phong"]\n'
                      # 1 % off the exponent: a real difference (not equivalent) that no check can see
                      '[[mutants]]\nname = "blinn one percent"\nprogram = "blinn"\n'
                      'find = "pow(max(dot(N, H), 0.0), shininess)"\n'
                      'replace = "pow(max(dot(N, H), 0.0), shininess * 1.01)"\nkills = ["blinn_phong"]\n',
                      encoding="utf-8")
    proc = run_cli("assignment", "mutants", "exercise4", "--program", "blinn", "--operator", "exponent", "--json",
                   "--no-catalogue", "--checked-in", listed, "--situations", "8", "--fail-on-survivors")
    assert proc.returncode == 3, proc.stdout + proc.stderr
    report = json.loads(proc.stdout)
    statuses = {m["after"]: m["status"] for m in report["mutants"]}
    assert statuses["float s = pow(max(dot(N, H), 0.0), shininess * 2.0);"] == "killed"
    assert [m["verdict"] for m in report["checked_in"]] == ["killed", "UNEXPECTED SURVIVOR"]
    assert report["counts"]["killed"] + report["counts"]["survived"] == 4
    assert "mutants [" in proc.stderr  # the progress bar


def test_a_usage_error_exits_2(tmp_path: Path) -> None:
    proc = run_cli("assignment", "mutants", "exercise4", "--checked-in", tmp_path / "missing.toml")
    assert proc.returncode == 2 and "no such file" in proc.stderr
    broken = tmp_path / "exercise4"
    shutil.copytree(ROOT / "reference_shaders" / "exercise4", broken)
    (broken / MUTANTS_FILE).write_text('[[mutants]]\nname = "x"\n', encoding="utf-8")
    manifest = broken / "assignment.toml"
    manifest.write_text(manifest.read_text(encoding="utf-8").replace(
        'scenes = "../../scenes"', f'scenes = "{ROOT / "scenes"}"'), encoding="utf-8")
    proc = run_cli("assignment", "mutants", broken, "--no-catalogue", "--operator", "wrap")
    assert proc.returncode == 2 and "mutants[0].kills" in proc.stderr
