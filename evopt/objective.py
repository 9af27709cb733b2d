"""The one sum of the objective: J = CAPEX + OPEX + penalties (eq. 23).

Every layer that needs J, or its CAPEX + OPEX part, calls :func:`total_eur` (the cost terms
themselves are objects in :mod:`evopt.model.costs`), on floats, numpy arrays or CasADi symbols.
"""


def total_eur(capex_eur, opex_eur, extra_eur=0.0):
    """CAPEX + OPEX + ``extra_eur`` [EUR]: the penalties (J), DIRECT's L1 violation term of the
    constrained formulation, or nothing (CAPEX + OPEX, what the constrained formulation minimises)."""
    return capex_eur + opex_eur + extra_eur
