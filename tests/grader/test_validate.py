"""``shadergrade assignment validate``: previews for a good assignment, file and key for each broken one.

Every problem the validator reports has a test here that checks its message (``file: key: problem``)
and the exit status of ``shadergrade assignment validate`` (run through ``grader.cli.main`` as an author
runs it) on a broken copy of a small assignment written into a temporary folder (two tasks on the sphere
at 32×32 pixels; a validation costs about a second of rendering and a worker's start).  Problems that
do not mask each other share one broken folder, validated once per module (``broken``, ``misspelt``);
a reference that does not compile or never finishes stops the rendered checks, so each has its own.
The small folder itself is valid: ``test_the_mutation_report_runs_from_validate_when_asked`` finds
nothing but the checked-in survivor it plants.  The built-in assignments must be valid:
``test_every_builtin_assignment_is_valid``.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest

from grader.assignment import builtin_assignments_dir, load_assignment
from grader.cli import EXIT_GRADED, EXIT_NOT_GRADABLE, main
from grader.errors import AssignmentError

from ..conftest import ROOT
from .conftest import run_cli

STARTER_VERT = (ROOT / "reference_shaders" / "exercise4" / "starter.vert").read_text(encoding="utf-8")

MANIFEST = f"""\
id = "tiny"
title = "Tiny: ambient and diffuse"
version = "1"
scenes = "{ROOT / "scenes"}"
starter_vertex = "starter.vert"
starter_fragment = "starter.frag"

[compare]
size = 32
pixel_tolerance = 0.02
min_match = 0.995
max_cluster = 4
edge_radius = 1

[interface.inputs.pos]
location = 0

[interface.inputs.normal]
location = 1

[interface.uniforms]
matVP = {{ type = "mat4", role = "matrix" }}
matGeo = {{ type = "mat4", role = "matrix" }}
matView = {{ type = "mat4", role = "matrix" }}
matProj = {{ type = "mat4", role = "matrix" }}
matMVP = {{ type = "mat4", role = "matrix" }}
ambient_color = {{ type = "vec3", role = "color" }}
k_d = {{ type = "vec3", role = "color", range = [0.0, 1.0] }}
light_dir = {{ type = "vec3", role = "direction" }}
light_color = {{ type = "vec3", role = "color" }}

[defaults]
ambient_color = [0.2, 0.15, 0.1]
k_d = [0.7, 0.5, 0.3]
light_dir = [0.3, 0.6, 1.0]
light_color = [0.8, 0.8, 0.8]

[programs.lambert]
vertex = "starter.vert"
fragment = "reference.frag"

[[tasks]]
id = "ambient"
title = "Ambient"
points = 1
difference = ["ambient_color"]
depends_on = ["ambient_color"]
references = ["lambert"]
base = {{ light_color = [0.0, 0.0, 0.0] }}

[[tasks.checks]]
name = "ambient on the sphere"
scene = "sphere"

[[tasks]]
id = "diffuse"
title = "Diffuse"
points = 1
difference = ["k_d", "light_color"]
depends_on = ["k_d", "light_color", "light_dir"]
references = ["lambert"]

[[tasks.checks]]
name = "diffuse on the sphere"
scene = "sphere"

[[tasks.checks]]
name = "light from the upper left"
scene = "sphere"
uniforms = {{ light_dir = [-0.6, 0.5, 0.6] }}

[[mistakes]]
id = "unclamped"
tasks = ["diffuse"]
variants = [{{ defines = ["MISTAKE_UNCLAMPED"] }}]
hint = "Clamp N·L."

[[mistakes]]
id = "no_ambient"
tasks = ["ambient"]
variants = [{{ defines = ["MISTAKE_NO_AMBIENT"] }}]
hint = "Add the ambient term."
"""

DECLARATIONS = """\
#version 330 core
in vec3 v_position;
in vec3 v_normal;
uniform vec3 ambient_color;
uniform vec3 k_d;
uniform vec3 light_dir;
uniform vec3 light_color;
out vec4 frag_color;
"""

REFERENCE = DECLARATIONS + """\
void main() {
    vec3 N = normalize(v_normal);
    float cosine = dot(N, normalize(light_dir));
#ifndef MISTAKE_UNCLAMPED
    cosine = max(cosine, 0.0);
#endif
    vec3 color = k_d * cosine * light_color;
#ifndef MISTAKE_NO_AMBIENT
    color += ambient_color;
#endif
    frag_color = vec4(color, 1.0);
}
"""

STARTER_FRAG = DECLARATIONS + """\
void main() {
    frag_color = vec4(0.0, 0.0, 0.0, 1.0);  // your lighting here
}
"""

# A loop no driver can finish: about 10⁸ sines per pixel.
ENDLESS = ("    float c = color.r;\n    for (int i = 0; i < 100000000; i++) { c += sin(c * 1.0001 + float(i)); }\n"
           "    frag_color = vec4(color + 1e-30 * c, 1.0);\n")


def tiny(folder: Path, manifest: str = MANIFEST, reference: str = REFERENCE, starter: str = STARTER_FRAG) -> Path:
    """Write the small assignment into ``folder`` (with the given manifest and shaders)."""
    folder.mkdir(parents=True)
    (folder / "assignment.toml").write_text(manifest, encoding="utf-8")
    (folder / "reference.frag").write_text(reference, encoding="utf-8")
    (folder / "starter.frag").write_text(starter, encoding="utf-8")
    (folder / "starter.vert").write_text(STARTER_VERT, encoding="utf-8")
    return folder


def changed(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def validate(folder: Path, *options: str) -> tuple[int, list[str]]:
    """``shadergrade assignment validate FOLDER``: (exit status, the problems it printed)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(["assignment", "validate", str(folder), "--out", str(folder.parent / "preview"), *options])
    lines = out.getvalue().splitlines()
    return status, [line.removeprefix("problem: ") for line in lines if line.startswith("problem: ")]


def one(problems: list[str], start: str, *parts: str) -> str:
    """The one problem that starts with ``start`` and holds every part."""
    hits = [p for p in problems if p.startswith(start) and all(part in p for part in parts)]
    assert len(hits) == 1, f"expected one problem {start!r} with {parts}, got {problems}"
    return hits[0]


# Broken at once, without masking each other: the starter does not compile; the ambient task zeroes the
# light (off in its base) instead of the ambient light, so what it isolates is 0; the diffuse task's
# difference names light_color, which its depends_on leaves out; a third diffuse check is lit from
# straight behind (the camera sees no lit pixel); a vary value is barely off the check's own direction;
# one mistake's define is misspelt; and a second mistake is the first one again.
BROKEN = changed(changed(changed(changed(changed(
    MANIFEST,
    'difference = ["ambient_color"]\ndepends_on = ["ambient_color"]',
    'difference = ["light_color"]\ndepends_on = ["ambient_color", "light_color"]'),
    'depends_on = ["k_d", "light_color", "light_dir"]',
    'depends_on = ["k_d", "light_dir"]\nvary = { light_dir = [[0.3, 0.6, 1.01]] }\n'
    'explained_by = { constant = ["ambient"] }'),
    'uniforms = { light_dir = [-0.6, 0.5, 0.6] }',
    'uniforms = { light_dir = [-0.6, 0.5, 0.6] }\n\n[[tasks.checks]]\nname = "lit from straight behind"\n'
    'scene = "sphere"\nuniforms = { light_dir = [0.0, 0.0, -1.0] }'),
    '"MISTAKE_NO_AMBIENT"', '"MISTAKE_NO_AMBIENCE"'),
    'hint = "Clamp N·L."',
    'hint = "Clamp N·L."\n\n[[mistakes]]\nid = "negative_light"\ntasks = ["diffuse"]\n'
    'variants = [{ defines = ["MISTAKE_UNCLAMPED", "MISTAKE_TWIN"] }]\nhint = "Clamp."')
TWIN_REFERENCE = changed(REFERENCE, "#ifndef MISTAKE_UNCLAMPED", "#ifndef MISTAKE_UNCLAMPED  // or MISTAKE_TWIN")


@pytest.fixture(scope="module")
def broken(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, list[str]]:
    folder = tiny(tmp_path_factory.mktemp("broken") / "tiny", BROKEN, TWIN_REFERENCE,
                  changed(STARTER_FRAG, "1.0);  // your", "1.0)  // your"))
    return folder / "assignment.toml", *validate(folder)


@pytest.fixture(scope="module")
def misspelt(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, list[str]]:
    reference = changed(changed(REFERENCE, "uniform vec3 light_color;", "uniform vec3 ligth_color;"),
                        "cosine * light_color", "cosine * ligth_color")
    folder = tiny(tmp_path_factory.mktemp("misspelt") / "tiny", reference=reference)
    return folder / "assignment.toml", *validate(folder)


# --- what loads or does not --------------------------------------------------------------------------


def test_a_broken_manifest_is_reported_with_file_and_key(tmp_path: Path) -> None:
    folder = tiny(tmp_path / "tiny", changed(MANIFEST, "max_cluster = 4", 'max_cluster = "four"'))
    status, problems = validate(folder)
    assert status == EXIT_NOT_GRADABLE
    one(problems, f"{folder / 'assignment.toml'}: compare.max_cluster:")


def test_a_value_outside_its_declared_range_is_refused_at_load(tmp_path: Path) -> None:
    folder = tiny(tmp_path / "tiny", changed(MANIFEST, "k_d = [0.7, 0.5, 0.3]", "k_d = [0.7, 1.5, 0.3]"))
    with pytest.raises(AssignmentError, match=r"defaults\.k_d.*outside the range \[0, 1\]"):
        load_assignment(folder)


# --- a reference that stops the rendered checks -------------------------------------------------------


def test_a_reference_that_does_not_compile_is_a_problem_not_a_crash(tmp_path: Path) -> None:
    folder = tiny(tmp_path / "tiny", reference=changed(REFERENCE, "vec3 N = normalize(v_normal);",
                                                       "vec3 N = normalize(v_normal)"))
    status, problems = validate(folder)
    assert status == EXIT_NOT_GRADABLE
    one(problems, f"{folder / 'assignment.toml'}: programs.lambert: the reference does not compile", "reference.frag:")


def test_a_reference_that_never_finishes_is_stopped_and_named(tmp_path: Path) -> None:
    folder = tiny(tmp_path / "tiny", reference=changed(REFERENCE, "    frag_color = vec4(color, 1.0);\n", ENDLESS))
    status, problems = validate(folder, "--timeout", "1")
    assert status == EXIT_NOT_GRADABLE
    one(problems, f"{folder / 'assignment.toml'}: programs.lambert: grading reference lambert",
        "did not finish within 1 CPU seconds")


# --- the problems of the broken folders ---------------------------------------------------------------


def test_a_reference_reading_a_misspelt_uniform_is_reported(misspelt: tuple[Path, int, list[str]]) -> None:
    manifest, status, problems = misspelt
    assert status == EXIT_NOT_GRADABLE
    one(problems, f"{manifest}: programs.lambert: the reference reads uniform 'ligth_color'",
        "did you mean 'light_color'?")


# What the broken folder must report, one problem each: (test id, the problem after "FILE: ", parts of its text).
BROKEN_PROBLEMS = [
    pytest.param("starter_fragment: the starter does not compile", ("starter.frag:10: missing `;`",),
                 id="a starter that does not compile"),
    pytest.param("tasks[1].difference (diffuse): light_color is not in depends_on", (),
                 id="a difference outside the term's factors"),
    pytest.param("tasks[0].difference (ambient): the term that zeroing light_color isolates is about zero in every "
                 "check", ("the difference does not remove the task's term",),
                 id="a difference that does not remove the term"),
    pytest.param("tasks[1].checks[2] (diffuse: lit from straight behind): the reference's term is about zero "
                 "everywhere", (), id="a check whose term is about zero"),
    pytest.param("tasks[1].checks[0] (diffuse: diffuse on the sphere): vary light_dir = (0.247427, 0.494855, "
                 "0.833006) changes reference 'lambert''s term in only 0% of its pixels", (),
                 id="a vary value that barely changes the term"),
    pytest.param("mistakes[2].variants[0] (no_ambient): define 'MISTAKE_NO_AMBIENCE' is not tested in "
                 "reference.frag", (), id="a misspelt mistake define"),
    pytest.param("mistakes[2].variants[0] (no_ambient): the variant passes ambient, which the mistake names", (),
                 id="a catalogued mistake that passes its task"),
    pytest.param("mistakes[1] (negative_light): variant 0 fails the checks that variant 0 of mistake 'unclamped' "
                 "fails", ("no check tells 'unclamped' and 'negative_light' apart",),
                 id="two mistakes no check tells apart"),
]


@pytest.mark.parametrize(("problem", "parts"), BROKEN_PROBLEMS)
def test_the_broken_folder_reports(broken: tuple[Path, int, list[str]], problem: str, parts: tuple[str, ...]) -> None:
    manifest, status, problems = broken
    assert status == EXIT_NOT_GRADABLE
    one(problems, f"{manifest}: {problem}", *parts)


def test_only_the_check_lit_from_behind_has_an_empty_term(broken: tuple[Path, int, list[str]]) -> None:
    _, _, problems = broken
    assert [p for p in problems if "about zero everywhere" in p] == [
        p for p in problems if "tasks[1].checks[2]" in p and "about zero everywhere" in p]


# --- the good folders ------------------------------------------------------------------------------


def test_the_mutation_report_runs_from_validate_when_asked(tmp_path: Path) -> None:
    folder = tiny(tmp_path / "tiny")
    # Halved diffuse must be killed; 1 % more diffuse is a real difference that no check can see, checked
    # in as if it had to be killed: the only problem the valid folder has.
    (folder / "mutants.toml").write_text(
        '[[mutants]]\nname = "half the diffuse"\nfind = "k_d * cosine"\nreplace = "0.5 * k_d * cosine"\n'
        'kills = ["diffuse"]\n'
        '[[mutants]]\nname = "one percent brighter"\nfind = "k_d * cosine"\nreplace = "1.01 * k_d * cosine"\n'
        'kills = ["diffuse"]\n', encoding="utf-8")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(["assignment", "validate", str(folder), "--out", str(tmp_path / "preview"), "--mutants"])
    text = out.getvalue()
    assert status == EXIT_NOT_GRADABLE, text
    assert "mutation score:" in text and "checked-in mutants (mutants.toml): 2" in text
    problems = [line for line in text.splitlines() if line.startswith("problem: ")]
    assert problems == [f"problem: {folder / 'mutants.toml'}: mutants[1] (one percent brighter): unexpected "
                        "survivor: must fail diffuse; fails nothing"], text
    assert (tmp_path / "preview" / "lambert" / "diffuse" / "01-reference.png").is_file()


def test_every_builtin_assignment_is_valid(tmp_path: Path) -> None:
    """Each built-in folder, as an author runs it (a subprocess): every check, catalogued mistake and lint."""
    folders = sorted(p for p in builtin_assignments_dir().iterdir() if (p / "assignment.toml").is_file())
    assert len(folders) >= 2
    for folder in folders:
        proc = run_cli("assignment", "validate", folder, "--out", tmp_path / folder.name)
        assert proc.returncode == EXIT_GRADED, proc.stdout + proc.stderr
        a = load_assignment(folder)
        variants = sum(len(m.variants) for m in a.mistakes)
        assert f"valid: {len(a.tasks)} tasks" in proc.stdout
        assert f"{variants} catalogued mistake variants" in proc.stdout
        for program in a.programs:
            assert (tmp_path / folder.name / program.id / a.tasks[0].id / "01-reference.png").is_file()
