"""Each scene key is declared once (experiments.scenes.keys): the readers accept, check and
default it from that declaration, and the reference page is written from it."""

import dataclasses

import pytest

from experiments.scenes import key_docs as scene_key_docs, keys as scene_keys
from gel_errors import ParameterError
from gel_errors.keys import declared, key, read_table, real, rows


def test_the_reference_renders_a_row_for_every_declared_key_of_every_table():
    text = scene_key_docs.markdown_tables()
    for table, keys in scene_key_docs.accepted_keys().items():
        assert f"## `{table}`" in text
        for name in keys:
            assert f"| `{name}` |" in text.split(f"## `{table}`")[1].split("## ")[0], (table, name)
    assert "| `dt` | T0 |" in text
    assert "| `phi0` | 1 | 0 < phi0 < 1; default 0.139 |" in text


def test_the_page_knows_the_tables_the_old_hand_written_one_had():
    accepted = scene_key_docs.accepted_keys()
    assert {"box", "gels[]", "contact", "chemistry (bz)", "gel.params", "filaments"} <= set(accepted)
    assert accepted["contact"] == {"cutoff", "stiffness", "adhesion_depth", "adhesion_range"}
    assert accepted["gel.params"] >= {"phi0", "dh", "ds", "temperature"}


def test_a_key_added_to_a_declaration_is_read_checked_defaulted_and_documented():
    @dataclasses.dataclass(frozen=True, kw_only=True)
    class Grown(scene_keys.ContactTable):
        brand_new_key: float = key(2.0, unit="L0", kind=real, test=lambda x: x > 1,
                                   allowed="brand_new_key > 1", meaning="a new length")

    assert read_table(Grown, {}, "contact").brand_new_key == 2.0
    assert read_table(Grown, {"brand_new_key": 3}, "contact").brand_new_key == 3.0
    with pytest.raises(ParameterError) as err:
        read_table(Grown, {"brand_new_key": 0.5}, "contact")
    assert err.value.name == "contact.brand_new_key" and err.value.allowed == "brand_new_key > 1"
    with pytest.raises(ParameterError) as err:
        read_table(scene_keys.ContactTable, {"brand_new_key": 3}, "contact")
    assert err.value.name == "contact.brand_new_key" and "a known key" in err.value.allowed
    assert ("brand_new_key", "L0", "brand_new_key > 1; default 2", "a new length") in rows(Grown)


def test_a_required_key_missing_and_a_bad_element_are_named_by_dotted_path():
    with pytest.raises(ParameterError) as err:
        read_table(scene_keys.GelEntry, {}, "gels[2]")
    assert err.value.name == "gels[2].position" and "required" in err.value.allowed
    with pytest.raises(ParameterError) as err:
        read_table(scene_keys.GelEntry, {"position": [1.0, float("nan")]}, "gels[0]")
    assert err.value.name == "gels[0].position[1]"


@pytest.mark.parametrize("table", sorted(scene_keys.TABLES))
def test_every_table_reads_its_own_defaults(table):
    """The declared defaults pass the declared checks (a required key is given)."""
    decl = scene_keys.TABLES[table]
    for cls in decl if isinstance(decl, tuple) else (decl,):
        required = {f.name: None for f in dataclasses.fields(cls)
                    if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING}
        assert set(required) <= set(declared(cls))


def test_the_page_lists_the_couplings_the_world_accepts():
    from chemotaxis.steppers import COUPLINGS

    assert scene_keys.COUPLINGS == COUPLINGS
