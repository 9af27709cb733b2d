"""What the requirements and the cost take of a design's ageing: its range at the car's end of
life, its SoH at a warranty year, and the battery replacements its fade calls for.

Every function takes the case and the design's metrics (``metrics["range_km"]``: a number, a
numpy array of designs, or a CasADi expression of the NLP) and returns the same kind.

Replacements are counted smoothly: a pack lasts t_eol years (the years to ``ageing.eol_soh``),
the car L years, so the car uses L / t_eol packs and L / t_eol - 1 replacements, a fraction
included (the share of a pack's life the car uses up; a replacement pack fades like the first).
The same expression counts the residual value of the last pack at the car's end of life: where
L < t_eol it is negative, a credit of the unused share of the first pack. It is smooth in the
design (no count switches at a whole number of packs), which the NLP needs.
"""

from __future__ import annotations

from .ageing import AgeingModel

HORIZON_YEARS = 40.0  # the years to end of life are looked for up to this (beyond: the horizon)


def model_of(case) -> AgeingModel:
    model = AgeingModel.from_case(case)
    if model is None:
        raise ValueError("the problem has no [ageing] section")
    return model


def life_years(case, distance_km=None):
    """The car's life [years]: ``ageing.life_years``, or the lifetime distance (``distance_km``:
    the NLP's parameter, default the file's) at km_per_day."""
    model = model_of(case)
    if model.spec.life_years is not None or distance_km is None:
        return model.life_years
    return distance_km / (365 * model.spec.km_per_day)


def soh_at(case, metrics: dict, years):
    """The SoH [-] after ``years`` (a number or an expression)."""
    return model_of(case).soh_after_of(metrics["range_km"], years)


def eol_range_km(case, metrics: dict, distance_km=None):
    """The range [km] with the capacity left at the end of the car's life."""
    return soh_at(case, metrics, life_years(case, distance_km)) * metrics["range_km"]


def years_to_eol(case, metrics: dict):
    """Years until the SoH reaches ``ageing.eol_soh`` (at most ``HORIZON_YEARS``)."""
    model = model_of(case)
    return model.years_to_of(metrics["range_km"], model.spec.eol_soh, HORIZON_YEARS)


def replacements(case, metrics: dict, distance_km=None):
    """Packs bought after the first [-], fractional, the residual value of the last one counted:
    negative where the first pack outlives the car (module docstring)."""
    return life_years(case, distance_km) / years_to_eol(case, metrics) - 1
