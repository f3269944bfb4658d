"""
Tuning of pendulum absorbers: rules, numerical and H-infinity optima, retuning while hoisting.

The public API is exported here (``tuning.den_hartog_tuning``, ``tuning.gamma_roots``,
``tuning.PAPER_SECTION5`` ...); the modules, from the bottom up:

* :mod:`~crane_absorber.tuning.geometry` -- the tuned absorber field, its bounds, the
  coupling (a, b, eps) of the linearised crane, damping in c2 and in d2;
* :mod:`~crane_absorber.tuning.spectrum` -- exact FRF peaks over a band and the
  :class:`Performance` of a crane at the design force;
* :mod:`~crane_absorber.tuning.results` -- the :class:`Tuning` every tuning returns;
* :mod:`~crane_absorber.tuning.rules` -- the paper's Eq 27, the corrected Den Hartog rule
  (effective mass ratio, gamma roots, eta limits) and why the paper's rule is wrong, the
  critical damping;
* :mod:`~crane_absorber.tuning.numerical` -- least payload amplitude at one frequency;
* :mod:`~crane_absorber.tuning.hinf` (with :mod:`~crane_absorber.tuning.minimax`) -- the
  H-infinity optimum, global and warm-started local search;
* :mod:`~crane_absorber.tuning.retuning` -- :func:`retune` to a new cable length and its
  :func:`schedule`;
* :mod:`~crane_absorber.tuning.curves` and :mod:`~crane_absorber.tuning.compare` -- the
  gamma(eta) curves and the side-by-side table of the ``tune`` command;
* :mod:`~crane_absorber.tuning.physical` -- :func:`from_physical`, a crane from SI values
  with the free geometry the corrected rule chooses where it is not given.

Only scipy, numpy and the core are used: no rclpy, no matplotlib.
"""

from crane_absorber.errors import TuningError
from crane_absorber.tuning.geometry import coupling, HOLDS, TUNABLE_KINDS
from crane_absorber.tuning.hinf import hinf_optimum
from crane_absorber.tuning.numerical import numerical_optimum
from crane_absorber.tuning.physical import from_physical
from crane_absorber.tuning.results import evaluate, Tuning
from crane_absorber.tuning.retuning import retune, RETUNE_MODES, Schedule, schedule
from crane_absorber.tuning.rules import (
    case3_coupling, corrected_den_hartog, corrected_eta_limit, critical_damping, den_hartog_d2,
    den_hartog_tuning, eta_limit, gamma_roots, PAPER_D2, paper_den_hartog, PAPER_SECTION5,
    replace_groups, RULES)
from crane_absorber.tuning.spectrum import (
    DEFAULT_BAND, DESIGN_FORCE_FRACTION, Performance, performance)

__all__ = ['DEFAULT_BAND', 'DESIGN_FORCE_FRACTION', 'PAPER_D2', 'PAPER_SECTION5',
           'RETUNE_MODES', 'RULES', 'TUNABLE_KINDS', 'Performance', 'Schedule', 'Tuning',
           'TuningError', 'corrected_den_hartog', 'corrected_eta_limit', 'coupling',
           'case3_coupling', 'critical_damping', 'den_hartog_d2', 'den_hartog_tuning',
           'eta_limit', 'evaluate', 'from_physical', 'gamma_roots', 'HOLDS', 'hinf_optimum',
           'numerical_optimum', 'paper_den_hartog', 'performance', 'replace_groups', 'retune',
           'schedule']
