"""
What every section of the report shares: the grids, the table row, the section record.

:class:`Settings` is the resolution of a run (the full one, :data:`QUICK` for tests);
:class:`Row` one line of the numbers table with its verdict; :class:`Section` what one section
produced (figures, rows, data for the JSON, text for the reports); and the small formatting and
comparison helpers the verdicts use.
"""

from dataclasses import dataclass, field
import math

from crane_absorber import cases
from crane_absorber.errors import check_choice, ParameterError
from crane_absorber.studies import continuation

COMMAND = '.venv/bin/python -m crane_absorber.reproduce --out docs'
"""The documented command that regenerates the reports."""

VERDICTS = ('reproduced', 'differs', 'new', 'used as stated', 'not reproduced')
"""Verdicts of the numbers table."""

COMPUTED_VERDICTS = ('reproduced', 'differs')
"""The verdicts a computation decides (either can come out); each row of them says why."""

SECTIONS = ('parameters', 'fig03', 'fig04', 'fig05', 'fig06', 'fig07', 'fig08', 'fig10',
            'fig11', 'fig12', 'fig13', 'conventions', 'broadband', 'design', 'directional',
            'whirling')
"""Sections of the reports, in order."""

DEG = 180.0 / math.pi
"""Degrees per radian: the report shows every angle in degrees."""


@dataclass(frozen=True)
class Settings:
    """Resolution of the report: the full one and the quick one (for tests)."""

    quick: bool = False
    map_points: int = 31
    sweep_points: int = 61
    sweep_settle: int = 20
    map_settle: int = 30
    surface_points: tuple = (41, 26)
    gamma_points: int = 201
    mc_duration: float = 1200.0
    mc_count: int = 48
    mc_scales: tuple = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
    design_lengths: int = 21
    design_masses: tuple = (250.0, 500.0, 1000.0, 2000.0)
    design_sizes: tuple = (1.5, 2.5, 4.0)
    descent: bool = True
    sweep_extra: int = continuation.DEFAULT_MAX_EXTRA
    sweep_zone_points: int = continuation.DEFAULT_ZONE_POINTS
    map_method: str = 'both'
    executor: object = field(default=None, compare=False, repr=False)
    """Where the studies' chunks run (:mod:`crane_absorber.execution`; None: here).
    Not a resolution: left out of the numbers JSON, and no number depends on it."""


QUICK = Settings(quick=True, map_points=5, sweep_points=6, sweep_settle=3, map_settle=4,
                 surface_points=(6, 4), gamma_points=21, mc_duration=45.0, mc_count=3,
                 mc_scales=(1.0,), design_lengths=3, design_masses=(500.0,),
                 design_sizes=(2.5,), descent=False, sweep_extra=0, map_method='linear',
                 sweep_zone_points=0)
"""Tiny grids: every file is produced, in seconds; the numbers are coarse."""


@dataclass
class Row:
    """
    One line of the numbers table.

    Raises
    ------
    ParameterError
        The verdict is not one of :data:`VERDICTS`, or a computed verdict
        (:data:`COMPUTED_VERDICTS`) has no ``why``.

    """

    where: str
    quantity: str
    paper: str
    ours: str
    verdict: str
    why: str = ''

    def __post_init__(self):
        check_choice('verdict', self.verdict, VERDICTS)
        if self.verdict in COMPUTED_VERDICTS and not self.why:
            # A computed verdict can come out either way: it must carry its reading.
            raise ParameterError(f'why of row {self.where!r} / {self.quantity!r}', self.why,
                                 'the reading behind a computed verdict')


@dataclass
class Section:
    """What one section produced."""

    name: str
    figures: list = field(default_factory=list)
    rows: list = field(default_factory=list)
    data: dict = field(default_factory=dict)
    text: dict = field(default_factory=dict)
    seconds: float = 0.0


def fmt(value, digits=4):
    """Return ``value`` with ``digits`` significant digits, or 'n/a' for None and NaN."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return 'n/a'
    return f'{value:.{digits}g}'


def close(ours, paper, rel):
    """Return whether ``ours`` is within the relative tolerance ``rel`` of ``paper``."""
    return abs(ours - paper) <= rel * abs(paper)


def verdict(ok):
    """Return the computed verdict: 'reproduced' if ``ok``, else 'differs'."""
    return 'reproduced' if ok else 'differs'


def case_name(kind):
    """Return the paper's name of absorber ``kind``: 'Case I', 'Case II' or 'Case III'."""
    return f'Case {cases.PAPER_CASE[cases.kind_of(kind)]}'
