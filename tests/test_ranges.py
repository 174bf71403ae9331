"""Each range once: a key's allowed range and its check come from one declaration
(gel_errors.ranges.Range), which the domain object checks with and the key reference page
prints.  For the contact, the run and the light tables, every key declared with a range
that its domain object also checks is refused by that object in the page's words."""

import inspect
import math
import re

import pytest

from chemotaxis.contact import Contact
from chemotaxis.world import World
from experiments.scenes.keys import ContactTable, LightSwitch, LoneRun, WorldLight, WorldRun
from experiments.scenes.key_docs import markdown_tables
from experiments.scenes.world import build_world
from gel_errors import ParameterError
from gel_errors.keys import declared, read_table, rows
from gel_errors.ranges import Range
from gels.light import SwitchedLight, UniformLight
from gels.stepping import SingleGelStepper


@pytest.fixture(scope="module")
def world():
    scene = {"box": {"size": [16.0, 10.0, 6.0]}, "gel": {"shape": [3, 3, 3]},
             "gels": [{"position": [4.0, 5.0]}, {"position": [12.0, 5.0]}]}
    return build_world(scene, seed=0)[0]


def _domains(world):
    """table -> what builds its domain object from keyword arguments."""
    return {
        ContactTable: lambda **kw: Contact((20.0, 20.0, 10.0), **kw),
        LightSwitch: lambda **kw: SwitchedLight(UniformLight(1.0), **kw),
        WorldLight: lambda **kw: SwitchedLight(UniformLight(1.0), **kw),
        WorldRun: lambda **kw: World(world.gels, world.grid, world.contact, **kw),
        LoneRun: lambda **kw: SingleGelStepper(world.gels[0], kw.pop("dt", 0.1), **kw),
    }


def _without_values(allowed: str) -> str:
    """A refusal's range with the values of its named bounds left out (``t_on = 3`` is
    ``t_on``), as the page states it."""
    return re.sub(r" = [-+0-9.eE]+", "", allowed)


def refused_in_the_page_words(build, name, spec) -> bool:
    """Whether ``build(name=a value outside the range)`` is refused naming ``name`` with
    the page's text of the range."""
    try:
        build(**{name: spec.within.outside()})
    except ParameterError as err:
        return err.name == name and _without_values(err.allowed) == spec.allowed
    return False


CASES = [(table, name) for table in (ContactTable, LightSwitch, WorldLight, WorldRun, LoneRun)
         for name, spec in declared(table).items() if spec.within is not None]


@pytest.mark.parametrize("table, name", CASES, ids=[f"{t.__name__}.{n}" for t, n in CASES])
def test_the_domain_object_refuses_in_the_words_of_the_page(world, table, name):
    spec = declared(table)[name]
    assert refused_in_the_page_words(_domains(world)[table], name, spec), (table, name)
    # the page prints the same words
    row = next(r for r in rows(table) if r[0] == name)
    assert row[2].startswith(spec.within.text)


def test_the_tables_declare_their_ranges():
    """At least the keys the issue names: the contact's four, the run's step keys, the
    light's times."""
    named = {t: {n for n, s in declared(t).items() if s.within is not None}
             for t in (ContactTable, WorldRun, LoneRun, LightSwitch)}
    assert named[ContactTable] == {"cutoff", "stiffness", "adhesion_depth", "adhesion_range"}
    assert {"dt", "mechanics_substeps", "check_every", "limit_every"} <= named[WorldRun]
    assert {"dt", "limit_phi_change"} <= named[LoneRun]
    assert named[LightSwitch] == {"t_on", "t_off"}


def test_the_reader_refuses_in_the_same_words_as_the_domain():
    spec = declared(ContactTable)["adhesion_depth"]
    with pytest.raises(ParameterError) as by_key:
        read_table(ContactTable, {"adhesion_depth": 0.5}, "contact")
    with pytest.raises(ParameterError) as by_domain:
        Contact((20.0, 20.0, 10.0), adhesion_depth=0.5)
    assert by_key.value.name == "contact.adhesion_depth"
    assert by_key.value.allowed == by_domain.value.allowed == spec.allowed
    assert "0 <= adhesion_depth <= 0.01 (0: no adhesion)" in markdown_tables()


def test_a_domain_that_words_its_range_otherwise_is_caught():
    spec = declared(ContactTable)["adhesion_depth"]

    def otherwise(adhesion_depth):
        if not 0 <= adhesion_depth <= 0.01:
            raise ParameterError("adhesion_depth", adhesion_depth, "0 <= depth <= 0.01")

    def not_at_all(adhesion_depth):
        return adhesion_depth

    assert not refused_in_the_page_words(otherwise, "adhesion_depth", spec)
    assert not refused_in_the_page_words(not_at_all, "adhesion_depth", spec)


@pytest.mark.parametrize("rng, text, inside, outside", [
    (Range("dt", low=0.0, low_open=True, unit="T0"), "dt > 0 (T0)", [1e-9, 3], [0, -1]),
    (Range("x", low=0.0, high=0.01), "0 <= x <= 0.01", [0, 0.01], [-1e-9, 0.02]),
    (Range(low=1, integer=True, words=("auto",)), "an integer >= 1 or 'auto'", [1, 7, "auto"],
     [0, 1.5, "other", True]),
    (Range("p", low=0.0, high=1.0, low_open=True, high_open=True, suffix=", or none"),
     "0 < p < 1, or none", [0.5], [0, 1]),
])
def test_a_range_states_what_it_tests(rng, text, inside, outside):
    assert rng.text == text
    for value in inside:
        assert rng.check(value, "v") == value
    for value in outside + [math.nan, math.inf, "1"]:
        if value == "auto" or (isinstance(value, str) and value in rng.words):
            continue
        with pytest.raises(ParameterError, match=re.escape(f"allowed {text}")):
            rng.check(value, "v")
    assert not rng.test(rng.outside()) or rng.outside() is math.nan


def test_a_bound_known_when_checking_is_shown_with_its_value():
    rng = Range("t_off", low="t_on", low_open=True, unit="T0")
    assert rng.text == "t_off > t_on (T0)"
    assert rng.test(1.0)  # the key alone cannot know t_on
    with pytest.raises(ParameterError, match=re.escape("allowed t_off > t_on = 2 (T0)")):
        rng.check(1.0, bounds={"t_on": 2.0})
    assert rng.check(3.0, bounds={"t_on": 2.0}) == 3.0
    assert inspect.signature(Range.check).parameters["bounds"].default is None
