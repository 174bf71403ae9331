"""The scene reference of the documentation lists exactly the keys the scene readers accept."""

from experiments import scene_key_docs


def test_every_accepted_scene_key_is_documented_and_every_documented_key_accepted():
    accepted = scene_key_docs.accepted_keys()
    assert {"scene", "box", "gel", "gels[]", "run", "chemistry (bz)"} <= set(accepted)
    assert scene_key_docs.mismatches(accepted) == []


def test_a_key_the_reader_accepts_but_the_reference_lacks_is_named():
    accepted = scene_key_docs.accepted_keys()
    accepted["box"] = accepted["box"] | {"brand_new_key"}
    accepted["contact"] = accepted["contact"] - {"stiffness"}
    assert scene_key_docs.mismatches(accepted) == [
        "box.brand_new_key is accepted by the scene reader but not documented",
        "contact.stiffness is documented but no scene reader accepts it"]


def test_the_reference_renders_a_table_per_scene_table():
    text = scene_key_docs.markdown_tables()
    for table in scene_key_docs.KEYS:
        assert f"## `{table}`" in text
    assert "| `dt` | T0 |" in text
