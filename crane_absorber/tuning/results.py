"""
The result of every tuning: a :class:`Tuning`, the tuned crane and how it performs.

Every result carries the absorber's stroke at the design force (:class:`Performance`),
because the absorber swings an order of magnitude more than the payload.
"""

from dataclasses import asdict, dataclass
import math

from crane_absorber import model
from crane_absorber.tuning.geometry import coupling, tuned_field
from crane_absorber.tuning.spectrum import design_band, Performance, performance, tuning_input


@dataclass(frozen=True)
class Tuning:
    """
    A tuned crane and how it performs.

    Attributes
    ----------
    rule : str
        'paper', 'corrected', 'numerical', 'optimal' (H-infinity) or 'critical'.
    crane : Crane
        The crane with its absorber tuned.
    geometry : str
        The absorber field that was tuned: 'arm_length' (Case III, h1 with h2 kept) or
        'length' (Case II, L2).
    value : float
        Its tuned value, m.
    damping : float
        Absorber damping c2, N m s/rad.
    roots : tuple of float
        All solutions of the rule in its group (gamma for Case III, eta for Case II), ascending;
        empty for the numerical tunings. ``value`` uses the smallest (the compact arm).
    effective_mass_ratio : float
        eps = S^2 / (m_t J) of the tuned crane.
    objective : float
        What was minimised: the payload amplitude at the forcing frequency ('numerical') or
        the band peak ('optimal'), rad; NaN for the rules.
    performance : Performance
        Response at the design force over the band.
    search : str
        How 'optimal' was found: 'global' (the Nelder-Mead search from Den Hartog) or
        'local' (the equal-peak Newton search from a start, :func:`hinf_optimum`); '' for
        the others.
    evaluations : int
        Payload FRFs (linear models) the search built; 0 for the closed-form rules.

    """

    rule: str
    crane: model.Crane
    geometry: str
    value: float
    damping: float
    roots: tuple
    effective_mass_ratio: float
    objective: float
    performance: Performance
    search: str = ''
    evaluations: int = 0

    @property
    def groups(self):
        """Return the paper groups of the tuned crane, with eps, b and a of its coupling."""
        out = self.crane.groups()
        a, b, eps = coupling(self.crane)
        out.update(eps=eps, b=b, a=a)
        return out

    def to_dict(self):
        """Return plain numbers (SI, rad) for JSON."""
        return {'rule': self.rule, 'kind': self.crane.kind, 'geometry': self.geometry,
                'value': self.value, 'damping': self.damping, 'roots': list(self.roots),
                'effective_mass_ratio': self.effective_mass_ratio,
                'objective': None if math.isnan(self.objective) else self.objective,
                'groups': self.groups,
                'performance': dict(asdict(self.performance),
                                    band=list(self.performance.band))}


def make_tuning(rule, crane, roots, band, force, objective=math.nan, search='',
                evaluations=0):
    """Return the :class:`Tuning` of a tuned crane, its performance over ``band`` at ``force``."""
    name, value = tuned_field(crane)
    return Tuning(rule=rule, crane=crane, geometry=name, value=value,
                  damping=crane.absorber.damping, roots=tuple(roots),
                  effective_mass_ratio=coupling(crane)[2], objective=objective,
                  performance=performance(crane, band, force), search=search,
                  evaluations=evaluations)


def evaluate(crane, *, band=None, force=None, rule='given'):
    """Return the crane as it is, as a :class:`Tuning` (rule ``rule``), to compare with tunings."""
    crane, force = tuning_input(crane, force)
    return make_tuning(rule, crane, (), design_band(crane, band), force)
