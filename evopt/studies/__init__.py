"""Studies: computations over problems that return rows (and a few typed records), never text.

- :mod:`.local`: the exact objective around a design (sensitivity, grids, profiles), no solver;
- :mod:`.optima`: re-solved optima (payload and capacity sweeps, cost sensitivity, shadow prices);
- :mod:`.compare`: every formulation with every strategy, and the penalty-weight study;
- :mod:`.paper`: the paper's study of one shipped vehicle;
- :mod:`.extensions`: regeneration, several cycles, Pareto fronts, a light van;
- :mod:`.sweep`: ``evopt sweep`` over any problem keys;
- :mod:`.progress`: the progress reporter a command passes down.

Every warm-started re-solve goes through :func:`evopt.optimize.resolve.resolve`.
"""
