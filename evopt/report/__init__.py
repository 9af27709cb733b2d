"""Reports: Markdown, CSV tables and figures built from result rows and the CSV files under
``results/``. A report reads; it never solves (it imports only ``errors``, ``atomic``, ``inputs``
and itself), and it is the only place that imports matplotlib.

- :mod:`.paper`: ``paper_reproduction.md``, the comparisons, ``extensions.md``, the figures and the
  index, from the CSVs (``evopt reproduce`` and ``--report-only``);
- :mod:`.paper_data`, :mod:`.paper_numbers`, :mod:`.claims`, :mod:`.study_tables`,
  :mod:`.paper_figures`: its parts; :mod:`.extensions`, :mod:`.comparison`: the other reports;
- :mod:`.figures`, :mod:`.figures_ext`: one PNG per function; :mod:`.tables`, :mod:`.reading`,
  :mod:`.format`: CSV and Markdown plumbing.
"""
