"""Parameter sweeps over any problem keys: ``evopt sweep`` and :func:`run_sweep`.

A sweep re-solves one problem over the full grid of one or more varied keys (``section.key``,
e.g. ``variables.payload_kg``, ``costs.battery_eur_per_kwh``, ``vehicle.curb_mass_kg``), in one
or more formulations, and gives one row per (point, formulation): the varied values, the
optimum x, J and its parts (CAPEX, OPEX, each penalty), the metrics, each requirement's margin
and multiplier, the solver facts, ``success`` and ``status`` (:meth:`evopt.optimize.result.SizingResult.to_dict`,
plus the columns ``point``, one per varied key, ``start``, ``penalty.*`` and ``message``).

Points
    The grid is the Cartesian product of the varied values in the order the keys are given, the
    last key varying fastest; ``point`` is the index in that order. A ``--vary`` spec
    ``KEY=START:STOP:COUNT`` gives ``numpy.linspace(START, STOP, COUNT)``. Every point's values
    are validated up front like ``--set`` values (one-line :class:`~evopt.errors.InputError`).

Re-solving, not rebuilding
    Keys that are NLP parameters (``costs.*``, ``penalties.*``, ``requirements.range_min_km``,
    ``requirements.c_rate_max_per_h``, ``requirements.soc_min`` and every ``variables.*``) are
    re-solved on one :class:`~evopt.optimize.sizer.Sizer` through ``param_changes``: the NLP is
    built once per formulation (per worker). A varied variable given as bounds in the problem is
    first fixed (at its first grid value, with ``Problem.with_overrides``) so that it becomes a
    parameter; its bounds no longer apply, so ``variables.payload_kg=0:600:7`` is valid. Every
    other numeric key (vehicle physics, powertrain, battery, regen, ``requirements.perf_*``)
    changes the model: such points get their own problem (``Problem.with_overrides``) and Sizer,
    a few of which are kept per worker for reuse.

Warm starts, and why the results do not depend on the workers or the chunks
    The points of each formulation are cut into *chains*: runs of at most ``chain`` (default
    10) consecutive points along the last varied key (a chain never crosses from the end of one
    line of the grid to the start of the next). The first point of a chain is solved cold, with
    the configured strategy (default ``direct_ipopt``: DIRECT seeds IPOPT). Each further point
    is solved warm: IPOPT alone (one start, the configuration's final smoothing width) from the
    previous point's optimum, moved along the secant through the two optima before it (from the
    third point of a chain on); if that does not succeed (and did not prove the requirements
    infeasible), the point is solved cold instead (:func:`evopt.optimize.resolve.resolve`). The
    ``start`` column says which: ``cold``, ``warm`` or ``cold-after-warm``. Strategies without
    an IPOPT stage (``direct``, ``grid``) solve every point cold. Solves keep no other state, so
    every point's result is fixed by the chain structure alone: the serial run, ``workers=N``,
    any chunking, a Dask cluster and an interrupted-and-resumed run give the same rows, bit for
    bit (a resumed chain warm-starts from the optima read back from the CSV or the parquet
    store, whose floats round-trip exactly). This is why the chains have a fixed length rather
    than one per worker or per chunk: those would make the results depend on N or on the
    timing. ``chain=1`` solves every point cold.

    Measured on the Zoe (warm against ``chain=1``, every point cold; sweeps of the fixed
    payload 0-600 kg, 100 points; the battery price, motor price, range limit, range penalty
    weight, 20-30 points each; curb mass and performance grade (rebuilt problems), 10 points
    each; penalty, constrained and slack): the largest difference in J is 1.7e-8 relative (most
    are below 1e-9), no warm solve failed, and no warm optimum was worse than the cold one by
    more than that. CPU time on the payload sweep: penalty 1.3 s warm against 5.7 s cold,
    constrained 5.8 s against 10.1 s, slack no gain (its slack variables dominate). Warm
    starting can in principle follow one local optimum past the point where another becomes
    better; the cold start of every chain bounds how far.

Chunks, and parallel runs
    The unit of work is a *chunk* (:mod:`.chunks`): neighbouring points of one or more chains,
    solved in order by one worker. Chunks are sized from the solve time the workers measure, so
    that each runs about 1.5 s (one chain per chunk until the first ones are timed; smaller
    at the end, so that every worker keeps something to do); ``chunk=N`` fixes N points a
    chunk. A chain longer than a chunk is split: its next chunk is handed out when the one
    before it is back, with the chain's last optima, so each point is solved as in a serial
    run. ``workers=N`` runs the chunks in N worker processes (``concurrent.futures``; forked
    from a forkserver that has imported evopt, or spawned where there is none; inside
    :func:`~.executors.shared_pool` every sweep and study of the block uses one pool); a
    ``scheduler`` (a Dask scheduler address, ``tcp://`` or, with a TLS security configuration
    in the Dask config, ``tls://``; ``"local"`` for a ``distributed.LocalCluster``; or a
    ``distributed.Client``) runs them on a Dask cluster, the problem and the solver
    configuration scattered to every worker once. At most two chunks per worker are in flight,
    and finished ones are taken as they complete, so memory stays bounded. Each worker keeps
    its Sizers (per problem variant), so each worker process builds each NLP once. A process
    solves one chunk at a time (IPOPT's linear solvers are not all thread-safe), so run Dask
    workers with one thread each (``dask worker ADDRESS --nthreads 1 --nworkers N``). A worker
    that dies is replaced by Dask and its chunk run again; a scheduler that goes away ends the
    sweep with :class:`~.cluster.SchedulerLost` (exit 4 on the command line), the rows so far
    kept for ``resume``. Dask is an optional extra (``pip install evopt-sizing[dask]``), imported only
    when a scheduler is given; the workers must be able to import ``evopt``.

The output file
    A CSV (:mod:`.store`), or for an ``out`` ending in ``.parquet`` a columnar store
    (:mod:`.parquet`: a folder of one parquet file per chunk, readable by
    ``pandas.read_parquet`` and ``dask.dataframe.read_parquet``; ``pip install
    evopt-sizing[parquet]``), with the same life: finished rows go to a hidden partial file (or
    folder) beside ``out`` as each chunk is done (flush and fsync), in completion order.
    ``resume=True`` reads it, drops a partially written last line (one without its newline: a
    process killed mid-write; a parquet part is renamed into place only when whole), checks
    that the rows belong to this sweep (the same columns, grid values, formulations and solver;
    else an InputError), keeps them and solves only the missing (point, formulation) pairs. At
    the end a CSV's rows are sorted by point and formulation (in the order of
    ``evopt.optimize.formulations.FORMULATIONS``) and the file is rewritten atomically, so it is
    identical whatever the order of completion; a parquet store keeps its parts (sort on
    reading) and replaces ``out`` whole. The rows hold no wall times for the same reason. Two
    sweeps must not write the same file at once. With ``keep_rows=False`` (a parquet ``out``
    only) no row is kept in memory: the store is the result.

Modules: :mod:`.grid` (specs, axes, points, chains), :mod:`.chunks` (the unit of work),
:mod:`.store` (the CSV), :mod:`.parquet` (the columnar store), :mod:`.executors` (solving
chunks serially or in processes), :mod:`.cluster` (on Dask), :mod:`.run` (:func:`run_sweep`).
"""

from __future__ import annotations

from .cluster import SchedulerLost
from .executors import make_row, shared_pool
from .grid import DEFAULT_CHAIN, grid_points, parse_vary
from .parquet import is_parquet, read_store, row_counts
from .run import run_sweep
from .store import read_rows

__all__ = ["DEFAULT_CHAIN", "SchedulerLost", "grid_points", "is_parquet", "make_row", "parse_vary", "read_rows",
           "read_store", "row_counts", "run_sweep", "shared_pool"]
