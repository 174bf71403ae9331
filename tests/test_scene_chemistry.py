"""A scene's [chemistry] table becomes a chemistry of gels; bad tables name the key."""

import pytest

from experiments.scenes.chemistry import build_chemistry, light_from_table, surface_from_table
from gel_errors import ParameterError
from gels.bz import BZChemistry
from gels.chemistry import PassiveChemistry
from gels.light import MovingStripe
from gels.sp import SPChemistry
from gels.surface import BathSurface, NoFluxSurface
from gels.thermal import ThermalChemistry


def test_each_kind_builds_its_chemistry_with_the_table_values():
    assert type(build_chemistry({})) is PassiveChemistry
    bz = build_chemistry({"kind": "bz", "noise": 0.02, "params": {"f": 0.7},
                          "surface": {"kind": "bath", "u_bath": 0.1}}, seed=3)
    assert isinstance(bz, BZChemistry) and bz.noise == 0.02 and bz.seed == 3
    assert bz.params.f == 0.7 and isinstance(bz.surface, BathSurface)
    assert bz.surface.u_bath == 0.1
    sp = build_chemistry({"kind": "sp", "alpha": 0.02,
                          "light": {"kind": "stripe", "intensity": 1.0, "width": 2.0,
                                    "speed": 0.1}})
    assert isinstance(sp, SPChemistry) and sp.alpha == 0.02
    assert isinstance(sp.light, MovingStripe)
    thermal = build_chemistry({"kind": "thermal", "interface_height": 5.0,
                               "heating_rate": 1.0, "cooling_time": 20.0})
    assert isinstance(thermal, ThermalChemistry) and thermal.cooling_time == 20.0
    assert isinstance(surface_from_table(None), NoFluxSurface)
    assert light_from_table(None) is None


@pytest.mark.parametrize("table, name, allowed", [
    ({"kind": "nope"}, "chemistry.kind", "one of"),
    ({"kind": "passive", "noise": 0.1}, "chemistry.noise", "one of"),
    ({"kind": "bz", "nois": 0.1}, "chemistry.nois", "noise"),
    ({"kind": "bz", "noise": 1.5}, "chemistry.noise", "0 <= noise < 1"),
    ({"kind": "bz", "surface": "sticky"}, "chemistry.surface", "bath"),
    ({"kind": "bz", "surface": {"kind": "bath", "u": 1}}, "chemistry.surface.u", "u_bath"),
    ({"kind": "sp", "k_dark": 0}, "chemistry.k_dark", "k_dark > 0"),
    ({"kind": "sp", "light": {"kind": "laser"}}, "chemistry.light.kind", "stripe"),
    ({"kind": "sp", "light": {"kind": "stripe", "widht": 2}}, "chemistry.light.widht", "width"),
    ({"kind": "bz", "params": {"epsilon": 0.3}}, "chemistry.params.epsilon", "eps"),
    ({"kind": "thermal", "heating_rate": 1.0, "cooling_time": 1.0},
     "chemistry.interface_height", "required"),
    ({"kind": "thermal", "interface_height": 1, "heating_rate": 1, "cooling_time": 0},
     "chemistry.cooling_time", "cooling_time > 0"),
])
def test_a_bad_table_names_the_key_and_what_is_allowed(table, name, allowed):
    with pytest.raises(ParameterError) as caught:
        build_chemistry(table)
    assert caught.value.name == name and allowed in str(caught.value)
