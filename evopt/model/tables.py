"""The efficiency tables evaluated in the model: the motor map over the fraction of peak power
and the pack's map over C-rate and temperature, for any :class:`~evopt.model.ops.Ops`.

A linear table is a constant plus slope changes times ``ops.pos(x - x_i)``: exact with Exact and
NumpyExact, smooth with Smooth; held flat beyond both ends (FASTSim's ``Clamp``). The step tables
(left, right or nearest point) are sums of jumps times ``ops.step``.
"""

from __future__ import annotations

import numpy as np


def linear_table(xs, ys, ops, x, scale=1.0):
    """The piecewise-linear interpolant through (xs, ys), held beyond the ends, at ``x / scale``.
    ``x`` and ``scale`` are in the same unit (watts for the power tables, so a smooth width in
    watts keeps its meaning); ``ys`` may be numbers or expressions."""
    numeric = all(isinstance(y, (int, float)) for y in ys)
    slopes = [(ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i]) for i in range(len(xs) - 1)] + [0.0]
    previous, kinks = 0.0, 0
    for x_i, s_i in zip(xs, slopes):
        if not numeric or s_i != previous:
            kinks = kinks + (s_i - previous) * ops.pos(x - x_i * scale)
        previous = s_i
    return ys[0] + kinks / scale


def map_efficiency(table, ops, p_w, p_max_w):
    """The motor map's efficiency at output p_w >= 0 [W] of peak p_max_w (``table.interpolation``:
    linear, or the value of the point to the left, to the right or the nearest, a tie going right)."""
    xs, ys = table.fraction, table.efficiency
    kind = table.interpolation
    if kind == "linear":
        return linear_table(xs, ys, ops, p_w, p_max_w)
    eta = ys[0]
    for i in range(1, len(xs)):
        jump = ys[i] - ys[i - 1]
        if kind == "left_nearest":  # the largest point <= the fraction
            eta = eta + jump * ops.step(p_w - xs[i] * p_max_w)
        elif kind == "nearest":  # the right point unless the left is nearer (ninterp's comparison)
            eta = eta + jump * ops.step((p_w - xs[i - 1] * p_max_w) - (xs[i] * p_max_w - p_w))
        else:  # right_nearest: the smallest point >= the fraction
            eta = eta + jump * (1 - ops.step(xs[i - 1] * p_max_w - p_w))
    return eta


def pack_efficiency(table, ops, p_term_w, e_bat_kwh, temperature_c):
    """The pack map's efficiency at the C-rate p_term_w / (1000 e_bat_kwh) [1/h] and the
    temperature [°C] (a number, or an expression: seasons of a modelled pack temperature):
    bilinear, each C-rate row first read at the temperature."""
    if isinstance(temperature_c, (int, float)):
        column = [float(np.interp(temperature_c, table.temperature_c, row)) for row in table.efficiency]
    else:
        column = [linear_table(table.temperature_c, row, ops, temperature_c) for row in table.efficiency]
    return linear_table(table.c_rate, column, ops, p_term_w, 1000 * e_bat_kwh)
