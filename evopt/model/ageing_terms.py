"""What the requirements and the cost take of a design's ageing: its range at the car's end of
life, its SoH at a warranty year, and the battery replacements its fade calls for.

Every function takes the case and the design's metrics (``metrics["range_km"]``: a number, a
numpy array of designs, or a CasADi expression of the NLP) and returns the same kind.

Replacements are counted smoothly: a pack lasts t_eol years (the years to ``ageing.eol_soh``),
the car L years, so the car uses L / t_eol packs and L / t_eol - 1 replacements, a fraction
included (the share of a pack's life the car uses up; a replacement pack fades like the first).
With the residual value counted, the same expression is also the value left in the last pack at
the car's end of life: where L < t_eol it is negative, a credit of the unused share of the first
pack. Without it, the count is (L / t_eol - 1)_+.
"""

from __future__ import annotations

from .ageing import AgeingModel

HORIZON_FACTOR = 4.0  # the years to end of life are looked for up to this many car lives (beyond: no replacement)


def model_of(case) -> AgeingModel:
    model = AgeingModel.from_case(case)
    if model is None:
        raise ValueError("the problem has no [ageing] section")
    return model


def soh_at(case, metrics: dict, years: float):
    """The SoH [-] after ``years``."""
    return model_of(case).soh_of(metrics["range_km"], (float(years),))[0]


def eol_range_km(case, metrics: dict):
    """The range [km] with the capacity left at the end of the car's life."""
    model = model_of(case)
    return model.soh_of(metrics["range_km"], (model.life_years,))[0] * metrics["range_km"]


def years_to_eol(case, metrics: dict):
    """Years until the SoH reaches ``ageing.eol_soh`` (at most ``HORIZON_FACTOR`` car lives)."""
    model = model_of(case)
    return model.years_to_of(metrics["range_km"], model.spec.eol_soh, HORIZON_FACTOR * model.life_years)


def replacements(case, metrics: dict, residual: bool, pos):
    """Packs bought after the first [-], fractional (module docstring); ``pos`` is (.)_+ (exact,
    or smooth in an NLP) and is used only without the residual value."""
    used = model_of(case).life_years / years_to_eol(case, metrics) - 1
    return used if residual else pos(used)
