"""The YAML legend (docs/legend.md): parsing, normalisation, and one test per validation problem."""
from __future__ import annotations

import dataclasses
import math
import textwrap

import jsonschema
import numpy as np
import pytest
import yaml

from anisonav.errors import InputError, LegendError
from anisonav.model.legend import Unit, legend_schema, load_legend, parse_legend

SOURCE = "legend.yaml"

# The example of docs/legend.md, plus a weak unit and units given by costs.  Line numbers matter below.
VALID = """\
units:
  - value: 1            # label value in the raster
    name: road
    colour: "#7F7F7F"   # overlay colour
    anisotropy: strong  # isotropic | weak | strong
    eigenvalues: [5, -3]
    azimuth: 45
  - value: 2
    name: orchard
    anisotropy: isotropic
    eigenvalue: 50
  - value: 3
    name: lake
    impassable: true
    color: "#03f"
  - value: 4
    name: furrows
    colour: forestgreen
    anisotropy: weak
    eigenvalues: [4, 9]
    azimuth: -30
    description: ploughed field, furrows north-north-west
  - value: 5
    name: current
    colour: tab:blue
    anisotropy: strong
    costs: [2, -1.5]
    azimuth: 405
  - value: 6
    name: meadow
    anisotropy: isotropic
    cost: 3
nodata: lake
"""


def yaml_text(text: str) -> str:
    return textwrap.dedent(text).lstrip("\n")


def problems_of(text: str) -> list[str]:
    """The problems ``parse_legend`` reports for ``text`` (it must refuse it)."""
    with pytest.raises(LegendError) as caught:
        parse_legend(yaml_text(text), SOURCE)
    assert str(caught.value) == "\n".join(caught.value.problems)
    return caught.value.problems


def assert_problem(text: str, line: int, who: str, *words: str) -> str:
    """Exactly one problem is at ``line`` for ``who`` and mentions all ``words``; return it."""
    prefix = f"{SOURCE}:{line}: {who}: "
    problems = problems_of(text)
    found = [p for p in problems
             if p.startswith(prefix) and all(w.lower() in p.lower() for w in words)]
    assert len(found) == 1, (prefix, words, problems)
    return found[0]


def one_unit(body: str) -> str:
    """A legend of one unit named ``u`` whose mapping starts on line 2 with ``value: 1``."""
    return "units:\n  - value: 1\n    name: u\n" + textwrap.indent(yaml_text(body), "    ")


STRONG_OK = "anisotropy: strong\neigenvalues: [5, -3]\nazimuth: 45\n"


# -- valid legends -------------------------------------------------------------------------------

def test_valid_legend_parses_to_the_right_units():
    legend = parse_legend(VALID, SOURCE)
    assert legend.source == SOURCE
    assert legend.nodata == "lake"
    assert legend.values == (1, 2, 3, 4, 5, 6)
    road, orchard, lake, furrows, current, meadow = legend.units
    assert road == Unit(1, "road", "strong", (5.0, -3.0), 45.0, False, "#7f7f7f", 2)
    assert orchard == Unit(2, "orchard", "isotropic", (50.0, 50.0), 0.0, False, None, 8)
    assert lake.impassable and lake.anisotropy == "isotropic" and lake.azimuth == 0.0
    assert all(math.isnan(x) for x in lake.eigenvalues)
    assert (lake.value, lake.name, lake.colour, lake.line) == (3, "lake", "#0033ff", 12)
    assert furrows == Unit(4, "furrows", "weak", (4.0, 9.0), 330.0, False, "#228b22", 16)
    # costs → eigenvalues sign(c)·c²; azimuth into [0, 360)
    assert current == Unit(5, "current", "strong", (4.0, -2.25), 45.0, False, "#1f77b4", 23)
    assert meadow == Unit(6, "meadow", "isotropic", (9.0, 9.0), 0.0, False, None, 29)
    assert all(type(u.value) is int and type(u.azimuth) is float for u in legend.units)


def test_parsing_is_deterministic():
    assert parse_legend(VALID, SOURCE) == parse_legend(VALID, SOURCE)


def test_units_and_legend_are_immutable():
    legend = parse_legend(VALID)
    with pytest.raises(dataclasses.FrozenInstanceError):
        legend.units[0].value = 7
    with pytest.raises(dataclasses.FrozenInstanceError):
        legend.nodata = "road"
    assert isinstance(legend.units, tuple)
    legend.units[0].matrix[0, 0] = 1e9  # a fresh array each time: the unit is untouched
    assert legend.units[0].matrix[0, 0] != 1e9


def test_lookups():
    legend = parse_legend(VALID)
    assert legend.unit_for_value(2).name == "orchard"
    assert legend.unit_for_value(np.uint8(4)).name == "furrows"
    assert legend.unit_for_value(np.array(5)).name == "current"
    assert legend.unit_for_value(3.0).name == "lake"
    assert legend.unit_for_value(7) is None and legend.unit_for_value(1.5) is None
    assert legend.unit_for_value(float("nan")) is None
    assert legend.unit_named("road").value == 1
    assert legend.unit_named("nothing") is None and legend.unit_named(1) is None


def test_the_papers_road_matrix():
    road = parse_legend(VALID).unit_named("road")
    r2 = 2 * math.sqrt(2)
    np.testing.assert_allclose(road.matrix, [[r2 + 1, r2], [r2, 1 - r2]], rtol=0, atol=1e-12)


def test_impassable_unit_has_no_matrix():
    with pytest.raises(ValueError, match="impassable"):
        parse_legend(VALID).unit_named("lake").matrix


def test_isotropic_and_weak_matrices():
    legend = parse_legend(VALID)
    np.testing.assert_allclose(legend.unit_named("meadow").matrix, 9 * np.eye(2), atol=1e-12)
    a = legend.unit_named("furrows").matrix  # along (λ=4) points 30° west of north
    along = np.array([-math.sin(math.radians(30)), math.cos(math.radians(30))])
    np.testing.assert_allclose(a @ along, 4 * along, atol=1e-12)


def test_nodata_defaults_to_impassable():
    assert parse_legend(one_unit(STRONG_OK)).nodata == "impassable"
    assert parse_legend(one_unit(STRONG_OK) + "nodata: impassable\n").nodata == "impassable"
    assert parse_legend(one_unit(STRONG_OK) + "nodata: u\n").nodata == "u"


@pytest.mark.parametrize("given, expected", [(-90, 270.0), (360, 0.0), (720.5, 0.5),
                                             ("-1.0e-20", 0.0), (0, 0.0)])
def test_azimuth_is_normalised(given, expected):
    text = one_unit(f"anisotropy: strong\neigenvalues: [5, -3]\nazimuth: {given}\n")
    assert parse_legend(text).units[0].azimuth == expected


@pytest.mark.parametrize("given, expected", [('"#ABC"', "#aabbcc"), ('"#00FF7f"', "#00ff7f"),
                                             ("Red", "#ff0000"), ("xkcd:sky blue", "#75bbfd"),
                                             ("tab:orange", "#ff7f0e"), ("r", "#ff0000")])
def test_colours_are_normalised(given, expected):
    assert parse_legend(one_unit(f"colour: {given}\n" + STRONG_OK)).units[0].colour == expected


def test_strong_units_without_negative_loops_are_accepted():
    for pair in ("[5, -3]", "[0, 0]", "[1, 0]", "[-3, 5]"):
        text = one_unit(f"anisotropy: strong\neigenvalues: {pair}\nazimuth: 0\n")
        assert parse_legend(text).units[0].anisotropy == "strong"


def test_anchors_and_merge_keys():
    text = yaml_text("""
        units:
          - &hill {value: 1, name: east, anisotropy: strong, eigenvalues: [5, -3], azimuth: 90}
          - {<<: *hill, value: 2, name: west, azimuth: 270}
        """)
    east, west = parse_legend(text).units
    assert (west.value, west.eigenvalues, west.azimuth, west.line) == (2, (5.0, -3.0), 270.0, 3)


def test_load_legend_reads_a_file(tmp_path):
    path = tmp_path / "legend.yaml"
    path.write_text("\ufeff" + VALID, encoding="utf-8")  # a byte-order mark is fine
    legend = load_legend(path)
    assert legend.source == str(path)
    assert legend == parse_legend(VALID, str(path))


# -- top-level problems -----------------------------------------------------------------------

def test_unknown_top_level_key_with_suggestion():
    assert_problem(one_unit(STRONG_OK) + "nodatta: impassable\n", 7, "legend",
                   "unknown key", "'nodatta'", "did you mean 'nodata'")


def test_unknown_key_without_close_match_has_no_suggestion():
    message = assert_problem(one_unit(STRONG_OK + "speed: 3\n"), 7, "u", "unknown key",
                             "speed")
    assert "did you mean" not in message


def test_top_level_must_be_a_mapping():
    assert_problem("- value: 1\n", 1, "legend", "mapping", "units")


def test_empty_legend():
    assert_problem("# nothing here\n", 1, "legend", "empty", "units")


def test_missing_units():
    assert_problem("nodata: impassable\n", 1, "legend", "missing 'units'")


@pytest.mark.parametrize("units, words", [("[]", "empty list"), ("3", "got 3"),
                                          ("{value: 1}", "a mapping")])
def test_units_must_be_a_non_empty_list(units, words):
    assert_problem(f"nodata: impassable\nunits: {units}\n", 2, "legend", "'units'",
                   "non-empty list", words)


def test_a_unit_must_be_a_mapping():
    assert_problem("units:\n  - road\n", 2, "unit #1", "mapping", "'road'")


def test_nodata_must_name_a_unit():
    assert_problem(one_unit(STRONG_OK) + "nodata: uu\n", 7, "legend", "nodata",
                   "'impassable' or the name of a unit", "'uu'", "did you mean 'u'")


def test_nodata_given_as_a_value_suggests_the_name():
    assert_problem(one_unit(STRONG_OK) + "nodata: 1\n", 7, "legend", "nodata",
                   "did you mean 'u'", "value 1")


# -- YAML and file problems -------------------------------------------------------------------

def test_malformed_yaml_reports_the_line():
    text = "units:\n  - value: 1\n    name: [road\n    anisotropy: strong\n"
    problems = problems_of(text)
    assert len(problems) == 1
    assert problems[0].startswith(f"{SOURCE}:4: legend: invalid YAML")


def test_malformed_yaml_mapping_values():
    problems = problems_of("units:\n  - value: 1\n    name: a: b\n")
    assert problems == [f"{SOURCE}:3: legend: invalid YAML: mapping values are not allowed here"]


def test_tabs_get_a_hint():
    assert_problem("units:\n\t- value: 1\n", 2, "legend", "invalid YAML", "spaces, not tabs")


def test_binary_file(tmp_path):
    path = tmp_path / "labels.tif"
    path.write_bytes(b"II*\x00\x08\x00\x00\x00" + bytes(range(128, 256)))
    with pytest.raises(LegendError) as caught:
        load_legend(path)
    assert len(caught.value.problems) == 1
    assert caught.value.problems[0].startswith(f"{path}:1: legend: not a UTF-8 text file")


def test_binary_but_utf8_file(tmp_path):
    path = tmp_path / "zeros.yaml"
    path.write_bytes(b"units:\n\x00\x00\x00")
    with pytest.raises(LegendError) as caught:
        load_legend(path)
    assert len(caught.value.problems) == 1
    assert caught.value.problems[0].startswith(f"{path}:1: legend: not a text file")


def test_control_character(tmp_path):
    path = tmp_path / "bell.yaml"
    path.write_bytes(b"units:\n  - value: 1\x07\n")
    with pytest.raises(LegendError, match=r"bell\.yaml:2: legend: not a YAML text file"):
        load_legend(path)


def test_missing_file_is_an_input_error(tmp_path):
    path = tmp_path / "absent.yaml"
    with pytest.raises(InputError, match="absent.yaml") as caught:
        load_legend(path)
    assert not isinstance(caught.value, LegendError) and caught.value.exit_code == 2


def test_directory_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match=str(tmp_path)):
        load_legend(tmp_path)


# -- unit fields ------------------------------------------------------------------------------

def test_unknown_unit_key_with_suggestion():
    assert_problem(one_unit("anisotropy: strong\neigenvalues: [5, -3]\nazimuth: 4\nazimth: 45\n"),
                   7, "u", "unknown key 'azimth'", "did you mean 'azimuth'")


def test_unknown_key_in_an_unnamed_unit():
    assert_problem("units:\n  - value: 1\n    nmae: u\n", 3, "unit #1", "unknown key 'nmae'",
                   "did you mean 'name'")


def test_missing_value():
    assert_problem("units:\n  - name: u\n" + textwrap.indent(STRONG_OK, "    "), 2, "u",
                   "missing 'value'")


def test_missing_name():
    text = "units:\n  - value: 1\n" + textwrap.indent(STRONG_OK, "    ")
    assert_problem(text + "  - value: 2\n", 6, "unit #2", "missing 'name'")


@pytest.mark.parametrize("value, words", [("1.5", "1.5"), ('"1"', "'1'"), ("true", "boolean"),
                                          ("[1]", "list"), ("", "null")])
def test_value_must_be_an_integer(value, words):
    text = f"units:\n  - name: u\n    value: {value}\n" + textwrap.indent(STRONG_OK, "    ")
    assert_problem(text, 3, "u", "value must be an integer", words)


@pytest.mark.parametrize("name, words", [('""', "''"), ("3", "quote"), ("yes", "boolean"),
                                         ("", "null"), ("[a]", "list")])
def test_name_must_be_a_non_empty_string(name, words):
    text = f"units:\n  - value: 1\n    name: {name}\n" + textwrap.indent(STRONG_OK, "    ")
    assert_problem(text, 3, "unit #1", "name must be a non-empty string", words)


def test_duplicate_value():
    text = one_unit(STRONG_OK) + "  - name: v\n    impassable: true\n    value: 1\n"
    assert_problem(text, 9, "v", "value 1", "already used", "line 2")


def test_duplicate_name():
    text = one_unit(STRONG_OK) + "  - value: 2\n    name: u\n    impassable: true\n"
    assert_problem(text, 8, "u", "name 'u'", "already used", "line 2")


def test_duplicates_are_found_even_among_invalid_units():
    text = "units:\n  - value: 1\n    name: u\n  - value: 1\n    name: v\n"
    assert_problem(text, 4, "v", "value 1", "already used", "line 2")


def test_duplicate_key():
    assert_problem(one_unit(STRONG_OK + "azimuth: 50\n"), 7, "u", "'azimuth'", "twice", "line 6")


def test_colour_and_color_together():
    assert_problem(one_unit('colour: red\ncolor: "#fff"\n' + STRONG_OK), 5, "u", "'color'",
                   "same field as 'colour'", "line 4")


@pytest.mark.parametrize("colour, words", [
    ('"#12345"', "'#12345'"),
    ('"#ggg"', "'#ggg'"),
    ("bleu", "did you mean 'blue'"),
    ("C0", "'C0'"),        # matplotlib's colour cycle: not deterministic
    ('"0.5"', "'0.5'"),    # a grey level: not a name
    ("[1, 0, 0]", "a list"),
    ("3", "3"),
])
def test_invalid_colour(colour, words):
    assert_problem(one_unit(f"colour: {colour}\n" + STRONG_OK), 4, "u", "colour",
                   "'#rrggbb', '#rgb' or a colour name", words)


def test_unquoted_hex_colour_is_a_yaml_comment():
    assert_problem(one_unit("colour: #7f7f7f\n" + STRONG_OK), 4, "u", "colour is empty",
                   "quote", "comment")


def test_missing_anisotropy():
    assert_problem(one_unit("eigenvalue: 3\n"), 2, "u", "missing 'anisotropy'",
                   "isotropic, weak or strong", "impassable")


@pytest.mark.parametrize("kind, words", [("Strong", "did you mean 'strong'"),
                                         ("anisotropic", "'anisotropic'"), ("2", "2")])
def test_invalid_anisotropy(kind, words):
    assert_problem(one_unit(f"anisotropy: {kind}\neigenvalue: 3\n"), 4, "u", "anisotropy",
                   "one of isotropic, weak, strong", words)


# -- isotropic units --------------------------------------------------------------------------

def test_isotropic_needs_eigenvalue_or_cost():
    assert_problem(one_unit("anisotropy: isotropic\n"), 2, "u", "missing 'eigenvalue' or 'cost'")


def test_isotropic_with_both_eigenvalue_and_cost():
    assert_problem(one_unit("anisotropy: isotropic\neigenvalue: 4\ncost: 2\n"), 6, "u",
                   "either 'eigenvalue' or 'cost'", "not both")


@pytest.mark.parametrize("key", ["eigenvalues", "costs"])
def test_isotropic_refuses_pairs_with_a_hint(key):
    assert_problem(one_unit(f"anisotropy: isotropic\n{key}: [3, 3]\n"), 5, "u", f"'{key}'",
                   "weak and strong", "eigenvalue: λ", "cost: c")


def test_isotropic_refuses_azimuth():
    assert_problem(one_unit("anisotropy: isotropic\neigenvalue: 3\nazimuth: 10\n"), 6, "u",
                   "'azimuth'", "isotropic")


@pytest.mark.parametrize("key", ["eigenvalue", "cost"])
def test_isotropic_must_not_be_negative(key):
    assert_problem(one_unit(f"anisotropy: isotropic\n{key}: -2\n"), 5, "u", key, "≥ 0", "-2")


@pytest.mark.parametrize("number, words", [('"3"', "'3'"), ("true", "boolean"),
                                           (".nan", "finite"), ("-.inf", "finite")])
def test_isotropic_must_be_a_finite_number(number, words):
    assert_problem(one_unit(f"anisotropy: isotropic\ncost: {number}\n"), 5, "u", "cost",
                   "number", words)


# -- weak and strong units --------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["weak", "strong"])
def test_pair_needs_eigenvalues_or_costs(kind):
    assert_problem(one_unit(f"anisotropy: {kind}\nazimuth: 3\n"), 2, "u",
                   "missing 'eigenvalues' or 'costs'", f"a {kind} unit")


def test_pair_with_both_eigenvalues_and_costs():
    assert_problem(one_unit("anisotropy: weak\neigenvalues: [4, 9]\ncosts: [2, 3]\nazimuth: 0\n"),
                   6, "u", "either 'eigenvalues' or 'costs'", "not both")


@pytest.mark.parametrize("key", ["eigenvalue", "cost"])
def test_pair_refuses_single_eigenvalue_with_a_hint(key):
    assert_problem(one_unit(f"anisotropy: strong\n{key}: 3\nazimuth: 0\n"), 5, "u", f"'{key}'",
                   "isotropic", "eigenvalues: [along, other]")


@pytest.mark.parametrize("pair, words", [
    ("[1, 2, 3]", ("exactly 2", "got 3")),
    ("[4]", ("exactly 2", "got 1")),
    ("4", ("list of 2 numbers", "got 4")),
    ("{a: 1}", ("list of 2 numbers", "a mapping")),
])
def test_pair_must_be_a_list_of_two(pair, words):
    for key in ("eigenvalues", "costs"):
        assert_problem(one_unit(f"anisotropy: weak\n{key}: {pair}\nazimuth: 0\n"), 5, "u", key,
                       *words)


@pytest.mark.parametrize("item, words", [('"4"', "'4'"), ("yes", "boolean"), ("x", "'x'"),
                                         (".nan", "finite"), (".inf", "finite")])
def test_pair_items_must_be_finite_numbers(item, words):
    for key in ("eigenvalues", "costs"):
        assert_problem(one_unit(f"anisotropy: strong\n{key}: [1, {item}]\nazimuth: 0\n"),
                       5, "u", key, "item 2", "number", words)


def test_pair_item_in_block_style_reports_its_own_line():
    text = one_unit("anisotropy: strong\neigenvalues:\n  - 1\n  - one\nazimuth: 0\n")
    assert_problem(text, 7, "u", "eigenvalues item 2", "'one'")


def test_missing_azimuth():
    assert_problem(one_unit("anisotropy: weak\neigenvalues: [4, 9]\n"), 2, "u",
                   "missing 'azimuth'", "clockwise from grid north")


@pytest.mark.parametrize("azimuth, words", [(".nan", "finite"), (".inf", "finite"),
                                            ("north", "'north'"), ('"45"', "'45'"),
                                            ("[45]", "a list"), ("false", "boolean")])
def test_invalid_azimuth(azimuth, words):
    assert_problem(one_unit(f"anisotropy: strong\neigenvalues: [5, -3]\nazimuth: {azimuth}\n"),
                   6, "u", "azimuth must be a", words)


def test_pyyaml_exponent_gets_a_hint():
    assert_problem(one_unit("anisotropy: strong\neigenvalues: [5, -3]\nazimuth: 1e2\n"), 6, "u",
                   "azimuth", "'1e2'", "1.0e+3")


@pytest.mark.parametrize("pair", ["[1, 0]", "[-1, 4]", "[0, 0]"])
def test_weak_must_be_positive_definite(pair):
    lam = yaml.safe_load(pair)
    assert_problem(one_unit(f"anisotropy: weak\neigenvalues: {pair}\nazimuth: 0\n"), 5, "u",
                   f"({lam[0]:g}, {lam[1]:g})", "positive definite")


def test_weak_from_costs_must_be_positive_definite():
    assert_problem(one_unit("anisotropy: weak\ncosts: [2, -1]\nazimuth: 0\n"), 5, "u",
                   "(from costs)", "(4, -1)", "positive definite")


@pytest.mark.parametrize("pair, words", [("[1, -0.9]", ("(1, -0.9)",)),
                                         ("[-1, -1]", ("(-1, -1)",)),
                                         ("[-3, 1]", ("(-3, 1)",))])
def test_strong_with_negative_loops_is_rejected(pair, words):
    assert_problem(one_unit(f"anisotropy: strong\neigenvalues: {pair}\nazimuth: 0\n"), 5, "u",
                   "negative", "loop", *words)


def test_strong_from_costs_with_negative_loops_is_rejected():
    assert_problem(one_unit("anisotropy: strong\ncosts: [1, -1]\nazimuth: 0\n"), 5, "u",
                   "(from costs)", "(1, -1)", "negative", "loop")


# -- impassable units -------------------------------------------------------------------------

@pytest.mark.parametrize("flag, words", [('"yes"', "'yes'"), ("1", "1"), ("", "null")])
def test_impassable_must_be_a_boolean(flag, words):
    assert_problem(one_unit(f"impassable: {flag}\n"), 4, "u", "impassable must be true or false",
                   words)


def test_impassable_with_a_model():
    text = one_unit("impassable: true\n" + STRONG_OK + "cost: 3\n")
    for line, key in ((5, "anisotropy"), (6, "eigenvalues"), (7, "azimuth"), (8, "cost")):
        assert_problem(text, line, "u", f"'{key}'", "impassable")


def test_impassable_false_is_a_normal_unit():
    unit = parse_legend(one_unit("impassable: false\n" + STRONG_OK)).units[0]
    assert not unit.impassable and unit.anisotropy == "strong"


# -- many problems at once --------------------------------------------------------------------

def test_every_problem_is_reported_at_once_in_line_order():
    text = yaml_text("""
        units:
          - value: 1
            name: road
            colour: purpel
            anisotropy: strong
            eigenvalues: [1, -0.9]
          - value: 1
            name: field
            anisotropy: weak
            eigenvalues: [0, 2]
            azimut: 3
          - name: pond
            anisotropy: isotropic
        nodata: lack
        extra: 1
        """)
    problems = problems_of(text)
    expected = [
        (2, "road", "missing 'azimuth'"),
        (4, "road", "did you mean 'purple'"),
        (6, "road", "negative"),
        (7, "field", "already used"),
        (7, "field", "missing 'azimuth'"),
        (10, "field", "positive definite"),
        (11, "field", "unknown key 'azimut'"),
        (12, "pond", "missing 'value'"),
        (12, "pond", "missing 'eigenvalue' or 'cost'"),
        (14, "legend", "nodata"),
        (15, "legend", "unknown key 'extra'"),
    ]
    assert len(problems) == len(expected), problems
    for problem, (line, who, words) in zip(problems, expected):
        assert problem.startswith(f"{SOURCE}:{line}: {who}: ") and words in problem, problem


def test_legend_error_is_an_input_error():
    with pytest.raises(InputError) as caught:
        parse_legend("units: []")
    assert isinstance(caught.value, LegendError) and caught.value.exit_code == 2
    assert caught.value.problems == ["<string>:1: legend: 'units' must be a non-empty list of "
                                     "units, got an empty list"]


# -- the JSON schema --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def validator():
    schema = legend_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def test_schema_is_fresh_and_of_draft_2020_12():
    schema = legend_schema()
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    schema["changed"] = True
    assert "changed" not in legend_schema()


def test_schema_accepts_the_valid_legend(validator):
    validator.validate(yaml.safe_load(VALID))
    for example in legend_schema()["examples"]:
        validator.validate(example)
        parse_legend(yaml.safe_dump(example))


def test_schema_describes_every_field():
    schema = legend_schema()
    unit = schema["$defs"]["unit"]["properties"]
    assert set(unit) == {"value", "name", "colour", "color", "anisotropy", "eigenvalues",
                         "eigenvalue", "costs", "cost", "azimuth", "impassable", "description"}
    resolved = {**unit, "colour": schema["$defs"]["colour"]}
    for field in [*resolved.values(), *schema["properties"].values()]:
        assert field.get("description"), field


@pytest.mark.parametrize("body", [
    "anisotropy: strong\neigenvalues: [5, -3]\nazimuth: 45\nazimth: 3\n",   # unknown key
    "anisotropy: strong\neigenvalues: [5, -3]\n",                          # no azimuth
    "anisotropy: weak\neigenvalues: [5, 0]\nazimuth: 3\n",                 # not definite
    "anisotropy: weak\neigenvalues: [5, 2, 1]\nazimuth: 3\n",              # three
    "anisotropy: strong\neigenvalues: [5, -3]\ncosts: [1, 1]\nazimuth: 3\n",  # both
    "anisotropy: isotropic\neigenvalues: [5, 5]\n",                        # pair for isotropic
    "anisotropy: isotropic\ncost: -1\n",                                   # negative
    "anisotropy: isotropic\n",                                             # no eigenvalue
    "anisotropy: sideways\neigenvalue: 3\n",                               # unknown anisotropy
    "impassable: true\nanisotropy: isotropic\n",                           # model on impassable
    "impassable: yes please\n",                                            # not a boolean
    "colour: '#12345'\nimpassable: true\n",                                # bad hex
    "colour: red\ncolor: red\nimpassable: true\n",                         # both spellings
])
def test_schema_and_parser_agree_on_invalid_units(validator, body):
    text = one_unit(body)
    assert not validator.is_valid(yaml.safe_load(text))
    problems_of(text)


def test_schema_rejects_unknown_top_level_key_and_missing_units(validator):
    assert not validator.is_valid({"units": [{"value": 1, "name": "a", "impassable": True}],
                                   "nodta": "impassable"})
    assert not validator.is_valid({"nodata": "impassable"})
    assert not validator.is_valid({"units": []})
