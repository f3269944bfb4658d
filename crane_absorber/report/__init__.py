"""
The paper-reproduction report: figures, numbers and verdicts.

Modules by job:

- :mod:`~crane_absorber.report.settings`: the grids (full and quick), the table row and the
  section record every section shares;
- :mod:`~crane_absorber.report.runs`: the sweeps and maps the sections run, and their curves
  and panels;
- :mod:`~crane_absorber.report.paper`: the parameters the paper states and what each figure
  shows; the figures themselves in :mod:`~crane_absorber.report.paper_cable_below` (Figs 3-8,
  Cases I and II) and :mod:`~crane_absorber.report.paper_tri_pendulum` (Figs 10-13, Case III);
- :mod:`~crane_absorber.report.beyond`: the studies beyond the paper;
- :mod:`~crane_absorber.report.markdown` and
  :mod:`~crane_absorber.report.reproduction_numbers`: writing the two reports and
  ``reproduction_numbers.json``;
- :mod:`~crane_absorber.report.cli`: the command ``python -m crane_absorber.reproduce``.

matplotlib is imported only when a figure is drawn, through :mod:`crane_absorber.plotting`.
"""
