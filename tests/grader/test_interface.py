"""'Did you mean': a suggestion of a compatible type, by the words inside the names, and none on a tie."""

from __future__ import annotations

import pytest

from grader.assignment import Assignment
from grader.interface import _fits, name_words, uniform_table


@pytest.mark.parametrize(("name", "glsl_type", "meant"), [
    ("MVP", "mat4", "matMVP"), ("mvpMatrix", "mat4", "matMVP"), ("uMVP", "mat4", "matMVP"),
    ("viewMat", "mat4", "matView"), ("modelMat", "mat4", "matGeo"), ("projMat", "mat4", "matProj"),
    ("MatAmb", "vec3", "k_a"), ("MatDif", "vec3", "k_d"), ("MatSpec", "vec3", "k_s"),
    ("light.ambient", "vec3", "ambient_color"), ("light.diffuse", "vec3", "light_color"),
    ("light.specular", "vec3", "light_color"), ("light.position", "vec3", "point_light_pos"),
    ("material.diffuse", "vec3", "k_d"), ("ligth_dir", "vec3", "light_dir"), ("u_eye", "vec3", "camera_pos"),
    # No compatible quantity, or two equally likely ones: no suggestion rather than a wrong one.
    ("size", "ivec2", None), ("objectColor", "vec3", None), ("MVP", "vec3", None),
])
def test_a_suggestion_has_a_compatible_type_and_the_words_of_the_name(assignment: Assignment, name: str,
                                                                     glsl_type: str, meant: str | None) -> None:
    assert uniform_table(assignment).suggest(name, fits=_fits(assignment, glsl_type)) == meant


def test_a_quantity_not_read_yet_breaks_a_tie(assignment: Assignment) -> None:
    table = uniform_table(assignment)
    assert table.suggest("uLight", fits=_fits(assignment, "vec3")) is None  # a light's what?
    assert table.suggest("uLight", fits=_fits(assignment, "vec3"), wanted=lambda q: q == "light_dir") == "light_dir"


def test_name_words_fold_synonyms_and_split_every_style() -> None:
    assert name_words("MatAmb") == {"mat", "ambient"}
    assert name_words("u_lightColour") == {"light", "color"}
    assert name_words("modelViewProjection") == name_words("MVP") == {"model", "view", "proj"}
    assert name_words("light.diffuse") == {"light", "diffuse"}
