"""Battery ageing inside the sizing loop: the end-of-life range, the warranty and the replacement
cost as requirement and cost entries, their shadow prices against finite differences of
re-solved optima, the shipped ageing optima against a grid on the exact model, and the result's
ageing fields."""

import json

import pytest

import evopt
from evopt import InputError
from evopt.cli import main
from evopt.model.ageing_terms import model_of
from evopt.model.parameters import param_values
from evopt.optimize.result import SizingResult
from evopt.optimize.sizer import Sizer

from .conftest import ROOT

NMC = {"ageing.cell_model": "nmc622_gr_DENSO50Ah_2021", "ageing.km_per_day": 50.0}
FAST = {"ageing.cell_model": "nmc811_grSi_LGMJ1_4Ah_2020", "ageing.km_per_day": 50.0}  # fades to 70 % in ~4 years
EOL_KM = 285.0  # above the paper optimum's 278 km at the car's end of life (8.2 years): binding
SHIPPED = ("renault_zoe_ze50_ageing", "tesla_model3_rwd_ageing")


@pytest.fixture(scope="module")
def eol_sizer():
    return Sizer(evopt.load_problem("renault_zoe", {**NMC, "requirements.range_eol_min_km": EOL_KM}))


def _fd(sizer, key, h, formulation="constrained"):
    """The central finite difference of re-solved optima's CAPEX + OPEX [EUR per unit of key]."""
    value = param_values(sizer.problem)[key.rpartition(".")[2]]
    plus = sizer.solve(formulation, changes={key: value + h})
    minus = sizer.solve(formulation, changes={key: value - h})
    assert plus.success and minus.success
    return (plus.cost_eur - minus.cost_eur) / (2 * h)


def test_the_end_of_life_range_binds_and_its_multiplier_is_the_finite_difference(eol_sizer):
    r = eol_sizer.solve()
    c = r.constraints["range_eol"]
    assert r.success and r.nlp == "condensed" and c.active and c.unit == "km"
    model = model_of(eol_sizer.problem)
    life = 150000.0 / (365 * 50.0)  # costs.distance_km over km a day
    # the value by hand: the cycle range times the SoH after the car's life, from the fade model
    assert c.value == pytest.approx(r.metrics["range_km"] * model.soh_of(r.metrics["range_km"], (life,))[0], rel=1e-12)
    assert c.value == pytest.approx(EOL_KM, rel=1e-7)
    # finite differences of re-solved optima (1 km each way)
    assert c.multiplier == pytest.approx(_fd(eol_sizer, "requirements.range_eol_min_km", 1.0), rel=1e-2)
    assert r.constraints["range"].margin > 5.0  # the new-car range no longer binds


def test_the_warranty_binds_and_its_multiplier_is_the_finite_difference():
    sizer = Sizer(evopt.load_problem("renault_zoe", {**FAST, "requirements.soh_min": 0.5, "requirements.soh_years": 8.0}))
    r = sizer.solve()
    c = r.constraints["soh"]
    assert r.success and c.active and c.value == pytest.approx(0.5, abs=1e-8)
    assert r.ageing["soh_at_warranty"] == pytest.approx(c.value, rel=1e-12)
    # 0.001 of SoH each way: finite differences of re-solved optima
    assert c.multiplier == pytest.approx(_fd(sizer, "requirements.soh_min", 1e-3), rel=1e-2)


def test_the_replacement_cost_counts_the_packs_the_fade_uses_up():
    problem = evopt.load_problem("renault_zoe", {**FAST, "costs.replacement_eur_per_kwh": 100.0})
    sizer = Sizer(problem)
    r = sizer.solve()
    a, e_bat = r.ageing, r.x["battery_capacity_kwh"]
    assert r.success and 0 < a["years_to_eol"] < a["life_years"]  # this cell needs a replacement
    assert a["replacements"] == pytest.approx(a["life_years"] / a["years_to_eol"] - 1, rel=1e-12)
    c = problem.spec.costs  # OPEX by hand: eq. 22 plus the replacement packs at 100 EUR/kWh
    opex = c.electricity_eur_per_kwh * r.metrics["spec_wh_per_km"] / 1000 * c.distance_km + 100.0 * e_bat * a["replacements"]
    assert r.opex_eur == pytest.approx(opex, rel=1e-12)
    # its price's shadow price dJ*/dp is E_bat x replacements (envelope theorem), against re-solves
    assert _fd(sizer, "costs.replacement_eur_per_kwh", 5.0) == pytest.approx(e_bat * a["replacements"], rel=1e-3)


def test_the_lifetime_distance_reaches_the_fade_as_a_parameter(eol_sizer):
    # dJ*/d(distance) through the car's life (an NLP parameter), against re-solves 1,000 km each way
    r = eol_sizer.solve(sensitivities=True)
    assert r.sensitivities["costs.distance_km"] == pytest.approx(_fd(eol_sizer, "costs.distance_km", 1000.0), rel=1e-4)


def test_the_result_shows_the_ageing_in_its_row_and_json(eol_sizer, capsys):
    r = eol_sizer.solve()
    a = r.ageing
    model = model_of(eol_sizer.problem)
    # the fields by hand, from the fade model at the optimum's range
    assert a["soh_at_life"] == pytest.approx(model.soh_of(r.metrics["range_km"], (a["life_years"],))[0], rel=1e-12)
    assert a["range_at_life_km"] == pytest.approx(r.constraints["range_eol"].value, rel=1e-12)
    assert a["years_to_eol"] is None  # this cell keeps 70 % beyond 40 years
    assert a["stressors"]["dod"] == pytest.approx(50.0 / r.metrics["range_km"], rel=1e-12)  # km a day over the range
    row = r.to_dict(flat=True)
    assert row["ageing.soh_at_life"] == a["soh_at_life"] and row["ageing.stressors.dod"] == a["stressors"]["dod"]
    assert row["constraints.range_eol.multiplier"] == r.constraints["range_eol"].multiplier
    assert SizingResult.from_flat(row).ageing == a
    args = ["solve", "renault_zoe", *[f"--set={k}={json.dumps(v)}" for k, v in NMC.items()],
            f"--set=requirements.range_eol_min_km={EOL_KM}", "--json"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ageing"]["soh_at_life"] == pytest.approx(a["soh_at_life"], rel=1e-6)
    assert out["constraints"]["range_eol"]["multiplier"] == pytest.approx(r.constraints["range_eol"].multiplier, rel=1e-4)


def test_without_ageing_the_result_has_none(zoe):
    r = Sizer(zoe).solve()
    assert r.ageing is None and not any(k.startswith("ageing.") for k in r.to_dict(flat=True))
    assert "range_eol" not in r.constraints and "soh" not in r.constraints


@pytest.mark.parametrize("key, value", [("requirements.range_eol_min_km", 250.0), ("requirements.soh_min", 0.7),
                                        ("requirements.soh_years", 8.0), ("costs.replacement_eur_per_kwh", 100.0)])
def test_an_ageing_key_needs_the_section(key, value):
    with pytest.raises(InputError, match=rf"{key}: needs an \[ageing\] section"):
        evopt.load_problem("renault_zoe", {key: value})


def test_the_warranty_needs_both_keys():
    with pytest.raises(InputError, match="requirements.soh_min: needs the key requirements.soh_years"):
        evopt.load_problem("renault_zoe", {**NMC, "requirements.soh_min": 0.7})


def test_a_re_solve_beyond_the_integrated_years_is_an_input_error(eol_sizer):
    # the file's life is 8.2 years: the NLP integrates 17; 400,000 km is 21.9 years
    with pytest.raises(InputError, match="costs.distance_km: gives 21.9 years: beyond the 17 years"):
        eol_sizer.solve(changes={"costs.distance_km": 400000.0})
    assert eol_sizer.solve(changes={"costs.distance_km": 250000.0}).success  # 13.7 years: within


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_ageing_optimum_matches_the_grid_and_finite_differences(name):
    problem = evopt.load_problem(ROOT / "problems" / f"{name}.toml")
    sizer = Sizer(problem)
    r = sizer.solve()
    c = r.constraints["range_eol"]
    assert r.success and c.active
    grid = Sizer(problem, "grid").solve("constrained")  # brute force on the exact model, independent of IPOPT
    assert grid.constraints["range_eol"].margin >= -1e-6 * c.limit
    assert r.cost_eur == pytest.approx(grid.cost_eur, rel=1e-4)
    # finite differences of re-solved optima (1 km each way)
    assert c.multiplier == pytest.approx(_fd(sizer, "requirements.range_eol_min_km", 1.0), rel=1e-2)
