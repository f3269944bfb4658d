"""
Option parsing and output handling shared by the study commands (sweep, map, descent, tune).

Every command describes a crane in one of two ways:

- **paper groups** (``--mu --eta --gamma --d1 --d2 --f1/--lam --n``, rates in units of the
  reference frequency Omega, with the scale ``--length`` m and ``--total-mass`` kg), built
  by :func:`crane_absorber.cases.from_groups`;
- **physical units** (``--payload-mass --cable-length --absorber-mass --arm-mass ...``, SI),
  built by :func:`crane_absorber.tuning.physical.from_physical`.

``--case`` names the absorber kind by the paper's case number (``none|1|2|3``) or by its
kind name (``cable``, ``below``, ``tri_pendulum``); inside, a case is always the kind, and
the outputs print the case number as before (:data:`CASE_LABELS`).

Mixing the two is an error. :func:`build_case` returns a :class:`CaseSpec` with the crane,
its side force and a builder that rebuilds it with some inputs changed (what ``--vary`` and
the map axes use). The absorber damping is in the hub bearing (relative, what a real device
has, as the node and the README take it) by default with physical units, on the absorber's
own angle (absolute, the paper's) with paper groups; ``--damping-mode`` chooses, and every
header says which is in use.

Every argument is checked before the output directory is touched; where the outputs go
and how they are written is :mod:`crane_absorber.tools._outputs` (its names re-exported
here).
"""

import argparse
import contextlib
from dataclasses import dataclass, field
import math
import sys
import textwrap

from crane_absorber import cluster, execution, model
from crane_absorber.cases import DESIGN_FORCE_FRACTION, from_groups, GROUPS
from crane_absorber.cases import kind_of, KINDS, PHYSICAL_ALLOWED, SCALE, TITLES
from crane_absorber.errors import check_band, check_finite, check_positive_int
from crane_absorber.errors import check_choice, check_positive, check_range
from crane_absorber.errors import check_non_negative, InputError, ParameterError, shown
from crane_absorber.errors import StudyError
from crane_absorber.tools import _args
from crane_absorber.tools._outputs import clean, CsvStream, make_directory  # noqa: F401
from crane_absorber.tools._outputs import MANIFEST, output_paths, OutputPaths  # noqa: F401
from crane_absorber.tools._outputs import print_json, record_outputs, write_csv  # noqa: F401
from crane_absorber.tuning.physical import from_physical

SCHEDULER_VARIABLE = execution.SCHEDULER_VARIABLE
CLUSTER_HELP = execution.CLUSTER_HELP

GROUP_OPTIONS = ('mu', 'eta', 'gamma', 'd1', 'd2', 'f1', 'lam', 'n')
"""Paper group options (dest names)."""

PHYSICAL = ('payload_mass', 'cable_length', 'payload_damping', 'absorber_mass',
            'payload_drop', 'absorber_length', 'arm_mass', 'arm_length', 'side_arm_length',
            'absorber_damping', 'force_amplitude', 'force_frequency')
"""Physical options (dest names), SI."""

CASE_LABELS = {'none': 'none', 'cable': '1', 'below': '2', 'tri_pendulum': '3'}
"""The ``--case`` label of each kind, as the commands print it (JSON ``case``, messages)."""

CASE_HELP = {'none': 'none: the payload alone',
             'cable': '1 or cable: absorber on the cable above the payload',
             'below': '2 or below: absorber hung below the payload',
             'tri_pendulum': "3 or tri_pendulum: tri-pendulum on the payload's cage"}
"""The ``--help`` text of each kind (its paper case number and its kind name)."""

GROUP_DEFAULTS = {
    'none': {'d1': 0.05, 'f1': 0.002, 'n': 1.0},
    'cable': {'mu': 0.5, 'eta': 1.0, 'd1': 0.05, 'd2': 0.05, 'f1': 0.002, 'n': 1.0},
    'below': {'mu': 0.05, 'eta': 1.0, 'd1': 0.05, 'd2': 0.1, 'f1': 0.002, 'n': 1.0},
    'tri_pendulum': {'mu': 0.05, 'eta': 10.0, 'd1': 0.05, 'd2': 0.04, 'f1': 0.002, 'n': 1.0},
}
"""Default groups per kind (Case III: the paper's section 5; gamma from the corrected rule)."""


_FINITE = _args.number(check_finite)
_POSITIVE_INT = _args.number(check_positive_int)
_PERIODS = _args.number(check_non_negative, note='forcing periods')


def finite_float(text):
    """
    Return the argparse value ``text`` as a finite float.

    A thin argparse wrapper of :func:`crane_absorber.errors.check_finite`
    (:func:`crane_absorber.tools._args.number`: the one wording of a refused value).
    """
    return _FINITE(text)


def positive_int(text):
    """
    Return the argparse value ``text`` as an integer >= 1.

    A thin argparse wrapper of :func:`crane_absorber.errors.check_positive_int`.
    """
    return _POSITIVE_INT(text)


TIME_LIMIT_S = 3600.0
"""
Longest estimated run a study command starts without ``--force-size``, s (one hour).

The estimate is the command's integration steps times its measured cost of one step (an
order of magnitude, stated in each command): a run refused here would take hours at least.
"""

MEMORY_SHARE = 0.5
"""Share of the available memory (``MemAvailable``) a command's arrays may fill."""

MEMORY_FALLBACK = 4 * 2 ** 30
"""The memory limit, bytes, where ``/proc/meminfo`` cannot be read."""


def memory_limit(meminfo='/proc/meminfo'):
    """Return the most bytes of arrays a command holds: half of ``MemAvailable``."""
    try:
        with open(meminfo, encoding='ascii') as stream:
            for line in stream:
                if line.startswith('MemAvailable:'):
                    return MEMORY_SHARE * int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return float(MEMORY_FALLBACK)


def count(value):
    """Return ``value`` (an int of any size) as a float for an estimate (inf when too big)."""
    try:
        return float(value)
    except OverflowError:
        return math.inf


def bytes_text(number):
    """'8.6 GB' (decimal units)."""
    for unit, size in (('TB', 1e12), ('GB', 1e9), ('MB', 1e6), ('kB', 1e3)):
        if number >= size:
            return f'{number / size:.3g} {unit}'
    return f'{number:.3g} B'


def duration_text(seconds):
    """'2.5 h', '40 min', '3.2e+05 days'."""
    for unit, size in (('days', 86400.0), ('h', 3600.0), ('min', 60.0)):
        if seconds >= size:
            return f'{seconds / size:.3g} {unit}'
    return f'{seconds:.3g} s'


def check_size(what, memory, seconds, force_size=False, cure=''):
    """
    Refuse a run whose estimate exceeds the machine or :data:`TIME_LIMIT_S` (one ERROR line).

    ``what``: the run in the user's words (its options and sizes); ``memory``: bytes of the
    arrays it will hold; ``seconds``: its estimated time; ``cure``: how to make it smaller.
    ``force_size`` (``--force-size``) lifts both limits. Called before anything is
    allocated or written.

    Raises
    ------
    InputError
        The estimate is over a limit.

    """
    if force_size:
        return
    over = []
    limit = memory_limit()
    if not memory <= limit:
        over.append(f'about {bytes_text(memory)} of arrays, over the limit of '
                    f'{bytes_text(limit)} (half the available memory)')
    if not seconds <= TIME_LIMIT_S:
        over.append(f'about {duration_text(seconds)} estimated, over the limit of '
                    f'{duration_text(TIME_LIMIT_S)}')
    if over:
        raise InputError(f'{what}: {" and ".join(over)}{"; " + cure if cure else ""}; '
                         '--force-size runs it anyway (an estimate, an order of magnitude)')


def point_count(text):
    """Return the argparse value ``text`` as a point count >= 1 (the estimate bounds it)."""
    return positive_int(text)


def periods(text):
    """Return the argparse value ``text`` as a number of periods >= 0."""
    return _PERIODS(text)


def case_type(kinds=KINDS):
    """
    Return the argparse type of ``--case``: a kind or a paper case number, as the kind.

    Only ``kinds`` are accepted (by their kind name or their paper alias, see
    :func:`crane_absorber.cases.kind_of`).
    """
    kinds = tuple(kind_of(k, 'case') for k in kinds)

    def case(text):
        try:
            kind = kind_of(text, 'case')
        except ParameterError:
            kind = None
        if kind not in kinds:
            raise argparse.ArgumentTypeError(
                f'invalid case {shown(text)}: expected one of '
                + ', '.join(CASE_LABELS[k] for k in kinds) + ' (or '
                + ', '.join(k for k in kinds if k != 'none') + ')')
        return kind
    return case


def check_band_option(option, low, high, message):
    """
    Return ``(low, high)`` of a range option checked by :func:`errors.check_band` (> 0).

    Raises
    ------
    InputError
        ``message`` (naming the option and the rule), when the band is not ``0 < LO < HI``.

    """
    try:
        return check_band(option, (low, high))
    except ParameterError:
        raise InputError(message) from None


def option_name(dest):
    """'cable_length' -> '--cable-length'."""
    return '--' + dest.replace('_', '-')


# --------------------------------------------------------------------------------------------
# Options


def new_parser(name, doc):
    """Return the argparse parser of command ``name``, its help the module docstring ``doc``."""
    return _args.parser(name, doc)


def parse_command_args(parser, argv):
    """Parse ``argv`` into the keyword arguments of a study command (``--out`` → out_dir)."""
    args = vars(parser.parse_args(argv))
    args['out_dir'] = args.pop('out')
    return args


def add_case_options(parser, default_case='3', cases=KINDS):
    """
    Add --case, the paper-group, scale and physical options and the force options.

    ``cases``: the kinds the command accepts (kinds or paper case numbers); ``--case`` takes
    each by its paper case number or its kind name and stores the kind.
    """
    kinds = tuple(kind_of(k, 'case') for k in cases)
    labels = ','.join(CASE_LABELS[k] for k in kinds)
    parser.add_argument('--case', default=default_case, type=case_type(kinds),
                        metavar='{' + labels + '}',
                        help='; '.join(CASE_HELP[k] for k in kinds)
                        + ' (default %(default)s)')
    g = parser.add_argument_group(
        'paper groups (rates in units of Omega = sqrt(g/L); defaults per case: none d1 0.05 '
        'f1 0.002; 1: mu 0.5 eta 1 d1 0.05 d2 0.05; 2: mu 0.05 eta 1 d1 0.05 d2 0.1; 3: mu '
        '0.05 eta 10 d1 0.05 d2 0.04 and gamma from the corrected Den Hartog rule)')
    g.add_argument('--mu', type=finite_float,
                   help='mass ratio: Case I M2/(M1+M2) (payload share), Case II M2/(M1+M2) '
                        '(absorber share), Case III M/(m+3M)')
    g.add_argument('--eta', type=finite_float,
                   help='length ratio: Cases I, II L1/L2; Case III l1/h2')
    g.add_argument('--gamma', type=finite_float, help='Case III arm ratio h1/h2 > 1')
    g.add_argument('--d1', type=finite_float, help='payload damping c1/(m_t l^2), units of '
                                                   'Omega')
    g.add_argument('--d2', type=finite_float, help='absorber damping c2/J, units of Omega')
    g.add_argument('--f1', type=finite_float,
                   help='side force as a fraction of the suspended weight, F/(m_t g) '
                        '(default 0.002)')
    g.add_argument('--lam', type=finite_float,
                   help="Cases I, II: the paper's force group, F = lam M2 L Omega^2")
    g.add_argument('--n', type=finite_float, help='forcing frequency omega/Omega')
    g.add_argument('--length', type=finite_float,
                   help='scale: cable length L (Case I: L1+L2), m (default 20)')
    g.add_argument('--total-mass', type=finite_float,
                   help='scale: suspended mass m_t, kg (default 1000)')
    p = parser.add_argument_group('physical units (SI; instead of the groups)')
    p.add_argument('--payload-mass', type=finite_float, help='payload (with hook/cage), kg')
    p.add_argument('--cable-length', type=finite_float,
                   help='cable from the suspension point to the hub (Case I: to the '
                        'absorber), m')
    p.add_argument('--payload-damping', type=finite_float,
                   help='c1 of the swing, N m s/rad (default 0)')
    p.add_argument('--absorber-mass', type=finite_float, help='Cases I, II: absorber, kg')
    p.add_argument('--payload-drop', type=finite_float,
                   help='Case I: cable from the absorber down to the payload L2, m')
    p.add_argument('--absorber-length', type=finite_float,
                   help='Case II: absorber pendulum L2, m (default: corrected Den Hartog)')
    p.add_argument('--arm-mass', type=finite_float, help='Case III: mass per arm M, kg')
    p.add_argument('--arm-length', type=finite_float,
                   help='Case III: h1, m (default: corrected Den Hartog)')
    p.add_argument('--side-arm-length', type=finite_float, help='Case III: h2, m')
    p.add_argument('--absorber-damping', type=finite_float,
                   help='c2, N m s/rad (default: Den Hartog with the tuned geometry, else 0)')
    p.add_argument('--force-amplitude', type=finite_float,
                   help=f'side force, N (default {DESIGN_FORCE_FRACTION} m_t g)')
    p.add_argument('--force-frequency', type=finite_float,
                   help='side-force frequency, rad/s (default Omega)')
    parser.add_argument('--damping-mode', choices=model.DAMPING_MODES,
                        help=DAMPING_HELP)
    parser.add_argument('--direction', choices=model.FORCE_DIRECTIONS,
                        help='side force perpendicular to the cable (follower, the paper; '
                             'default with groups) or horizontal (wind; default with physical '
                             'units)')


DAMPING_DEFAULTS = {'physical': 'relative', 'groups': 'absolute'}
"""The absorber damping of each way of giving the crane when --damping-mode is not given."""

DAMPING_HELP = ("absorber damping in the hub bearing, on th2' - th1' (relative: a real "
                "device's damper; the default with physical units) or on the absorber's "
                "absolute angle (absolute: the paper's; the default with paper groups)")
"""The ``--help`` text of ``--damping-mode`` (the study commands and ``tune``)."""

DAMPING_WORDS = {'relative': 'relative (hub bearing)', 'absolute': "absolute (the paper's)"}


def damping_text(mode, defaulted, physical):
    """
    Return how a header names the absorber damping in use.

    ``defaulted``: the mode was not given (then the text says whose default it is).
    """
    text = 'damping ' + DAMPING_WORDS[mode]
    if defaulted:
        text += ', the default with ' + ('physical units' if physical else 'paper groups')
    return text


def add_output_options(parser, command, plot_option=False):
    """Add --out, --force, --json and --progress (and --no-plot with ``plot_option``)."""
    if plot_option:
        parser.add_argument('--no-plot', dest='plot', action='store_false',
                            help='write the CSV only')
    parser.add_argument('--out', default=None, metavar='DIR',
                        help=f'output directory (default out/{command}/)')
    parser.add_argument('--force', action='store_true',
                        help='replace existing outputs (without it only those the command '
                             'wrote itself in its default directory are replaced)')
    parser.add_argument('--json', dest='json_output', action='store_true',
                        help='print a JSON result on stdout')
    parser.add_argument('--progress', action='store_true',
                        help='draw the progress bar on stderr even when it is not a terminal')
    add_force_size_option(parser)


def add_force_size_option(parser):
    """Add --force-size (run although the size estimate is over a limit)."""
    parser.add_argument('--force-size', action='store_true',
                        help='run even when the estimated memory (half the available) or '
                             f'time ({TIME_LIMIT_S / 3600:g} h) is over its limit')


def add_execution_options(parser, chunk_default=None, chunk_unit=None):
    """
    Add --workers and --scheduler (and --chunk when ``chunk_unit`` is given).

    ``chunk_default`` None: the study's own default (all in one chunk here, small chunks on
    a cluster). Appends :data:`CLUSTER_HELP` to the parser's epilog.
    """
    g = parser.add_argument_group(
        'where the study runs (default: in this process)',
        textwrap.fill('both cluster options need dask and distributed, an optional install: '
                      + cluster.DASK_INSTALL, 88))
    g.add_argument('--workers', type=positive_int, metavar='N',
                   help='start a local Dask cluster of N worker processes and run on it')
    g.add_argument('--scheduler', metavar='ADDRESS',
                   help='run on an existing Dask cluster, tcp://HOST:PORT (default '
                        f'${SCHEDULER_VARIABLE} when set)')
    if chunk_unit is not None:
        shown = ('%(default)s' if chunk_default is not None else
                 'all in one chunk here, one a chunk on a cluster')
        g.add_argument('--chunk', type=positive_int, default=chunk_default,
                       help=f'{chunk_unit} per chunk (one task on a cluster; default {shown})')
    parser.epilog = (parser.epilog or '').rstrip() + '\n\n' + CLUSTER_HELP


def check_execution(workers=None, scheduler=None):
    """
    Check --workers and --scheduler together (before any output is touched).

    Raises
    ------
    InputError
        Both options given.

    """
    if workers is not None and scheduler:
        raise InputError(f'--workers {workers} and --scheduler {shown(scheduler)}: give one '
                         "(the scheduler's own workers run the study)")


@contextlib.contextmanager
def executor(workers=None, scheduler=None, environ=None, err=None):
    """
    Yield the executor of --workers / --scheduler (in-process without either); stop it after.

    What the executor found odd about the cluster's workers (:attr:`~crane_absorber.studies.
    execution.DaskExecutor.warnings`) is printed to ``err`` (default stderr) first.

    Raises
    ------
    InputError
        Both options given.
    crane_absorber.errors.ClusterError
        The cluster cannot be started or reached.

    """
    check_execution(workers, scheduler)
    with execution.opened(workers, scheduler, environ, err or sys.stderr) as runner:
        yield runner


STUDY_ERRORS = (InputError, model.ModelError, StudyError)
"""What a study command prints as ``ERROR: ...`` (exit 1)."""

INTERRUPTED = 130
"""Exit status after Ctrl-C (the chunks on a cluster cancelled, the cluster stopped)."""


def add_integration_options(parser, settle, measure, steps):
    """Add --settle, --measure and --steps-per-period."""
    parser.add_argument('--settle', type=periods, default=settle,
                        help='forcing periods of settling (default %(default)s)')
    parser.add_argument('--measure', type=positive_int, default=measure,
                        help='forcing periods measured (default %(default)s)')
    parser.add_argument('--steps-per-period', type=positive_int, default=steps,
                        help='RK4 steps per forcing period (default %(default)s)')


# --------------------------------------------------------------------------------------------
# Building the crane


@dataclass
class CaseSpec:
    """
    A crane as given on the command line.

    Attributes
    ----------
    kind : str
        The absorber kind (:data:`crane_absorber.cases.KINDS`).
    mode : str
        'groups' or 'physical'.
    inputs : dict
        The complete inputs of :meth:`build` (groups and scale, or physical fields), with
        the choices (damping_mode, direction).
    crane : Crane
    force : SideForce
    notes : list of str
        What was chosen for the user (e.g. gamma from the corrected rule).
    damping_default : bool
        The damping mode is the default of the way the crane was given
        (:data:`DAMPING_DEFAULTS`), not ``--damping-mode``.
    given : str
        How the crane was given on the command line ('groups' or 'physical'; a physical
        crane mapped over group axes keeps 'physical' here).

    """

    kind: str
    mode: str
    inputs: dict
    crane: model.Crane = None
    force: model.SideForce = None
    notes: list = field(default_factory=list)
    damping_default: bool = False
    given: str = None

    def __post_init__(self):
        if self.given is None:
            self.given = self.mode

    @property
    def damping_mode(self):
        """Return the absorber damping mode in use ('relative' or 'absolute')."""
        return self.inputs['damping_mode']

    def damping(self):
        """Return the header's words for the absorber damping in use (and whose default)."""
        return damping_text(self.damping_mode, self.damping_default,
                            self.given == 'physical')

    def warnings(self):
        """Return what is out of the model or infeasible in the crane (:func:`absorber_fit`)."""
        return absorber_fit(self.crane)

    @property
    def case(self):
        """Return the ``--case`` label of the kind ('none', '1', '2', '3'), as printed."""
        return CASE_LABELS[self.kind]

    def build(self, **changes):
        """Return ``(crane, force)`` with some inputs changed (names of :attr:`inputs`)."""
        unknown = set(changes) - set(self.names())
        if unknown:
            raise InputError(f'{", ".join(sorted(unknown))}: not an input of a {self.mode} '
                             f'case {self.case} crane (inputs: {", ".join(self.names())})')
        values = dict(self.inputs, **changes)
        if self.mode == 'physical':
            # A new forcing frequency replaces the other way of giving it.
            if changes.get('n') is not None:
                values['force_frequency'] = None
            elif changes.get('force_frequency') is not None:
                values['n'] = None
        if self.mode == 'groups':
            return from_groups(self.kind, **_group_kwargs(self.kind, values))
        return from_physical(self.kind, values)[:2]

    def names(self):
        """Return the input names :meth:`build` and the map axes accept."""
        if self.mode == 'groups':
            return tuple(k for k in GROUPS[self.kind] + SCALE
                         if k != 'lam' or 'lam' in self.inputs)
        return PHYSICAL_ALLOWED[self.kind] + ('n',)

    def builder(self):
        """Return a builder of ``(crane, force)`` from changed inputs (its ``case``: the kind)."""
        def build(**changes):
            return self.build(**changes)
        build.case = self.kind
        return build

    def groups(self):
        """Return the paper groups of the crane (those of the Crane, plus n and f1)."""
        out = self.crane.groups()
        omega = out['omega']
        r = self.crane.reduce()
        out['n'] = self.force.frequency / omega
        out['f1'] = self.force.amplitude / (r.hub_mass * self.crane.gravity)
        out['total_mass'] = r.hub_mass
        return out

    def as_groups(self):
        """Return the same crane as a groups :class:`CaseSpec` (scale kept)."""
        if self.mode == 'groups':
            return self
        g = self.groups()
        inputs = {k: g[k] for k in GROUPS[self.kind] if k in g and k != 'lam'}
        inputs.update(length=g['length'], total_mass=g['total_mass'],
                      damping_mode=self.inputs['damping_mode'],
                      direction=self.inputs['direction'])
        if self.kind == 'none':
            inputs.update(length=self.crane.payload.cable_length)
        spec = CaseSpec(self.kind, 'groups', inputs, notes=list(self.notes),
                        damping_default=self.damping_default, given=self.given)
        spec.crane, spec.force = spec.build()
        return spec

    def describe(self):
        """Return one line: the case and its groups (and SI sizes)."""
        g = self.groups()
        keys = [k for k in ('mu', 'gamma', 'eta', 'd1', 'd2', 'f1', 'n') if k in g
                and not (k == 'd2' and self.kind == 'none')]
        text = ', '.join(f'{k} = {g[k]:.4g}' for k in keys)
        r = self.crane.reduce()
        return (f'{TITLES[self.kind]}: {text} (L = {g["length"]:.4g} m, m_t = '
                f'{r.hub_mass:.4g} kg, Omega = {g["omega"]:.4g} rad/s, force '
                f'{self.force.amplitude:.4g} N {self.force.direction}, {self.damping()})')

    def summary(self):
        """Return the JSON entries every study prints about its crane and its warnings."""
        return {'damping_mode': self.damping_mode, 'damping_default': self.damping_default,
                'warnings': self.warnings()}


def _group_kwargs(kind, values):
    """Return the keyword arguments of :func:`cases.from_groups` among ``values``."""
    keys = GROUPS[kind] + SCALE + ('damping_mode', 'direction')
    return {k: values[k] for k in keys if values.get(k) is not None}


def _names(dests):
    """Return the options of dest names, as '--a, --b'."""
    return ', '.join(map(option_name, dests))


def build_case(options, allow_physical=True):
    """
    Return a :class:`CaseSpec` from parsed options (a dict of dest names).

    ``options['case']`` is a kind or a paper case number (default '3'). Without
    ``options['damping_mode']`` the absorber damping is :data:`DAMPING_DEFAULTS` of the way
    the crane is given: relative (the hub bearing) in physical units, absolute in groups.

    Raises
    ------
    InputError
        Groups mixed with physical options, options of another case, missing inputs.
    crane_absorber.errors.ModelError
        Values out of range (the model's own checks).

    """
    kind = kind_of(options.get('case', '3'), 'case')
    physical = [n for n in PHYSICAL if options.get(n) is not None]
    groups = [n for n in GROUP_OPTIONS + SCALE if options.get(n) is not None]
    if physical and not allow_physical:
        raise InputError('this command takes paper groups only')
    if physical and [n for n in groups if n != 'n']:
        raise InputError(f'give either paper groups ({_names(groups)}) or physical units '
                         f'({_names(physical)}), not both')
    mode = options.get('damping_mode')
    defaulted = mode is None
    if defaulted:
        mode = DAMPING_DEFAULTS['physical' if physical else 'groups']
    check_choice('damping_mode', mode, model.DAMPING_MODES)
    if physical:
        spec = _physical_spec(kind, options, physical, mode)
    else:
        spec = _groups_spec(kind, options, groups, mode)
    spec.damping_default = defaulted
    return spec


def _physical_spec(kind, options, given, mode):
    """Return the :class:`CaseSpec` of a crane in physical units, its chosen defaults frozen."""
    wrong = [n for n in given if n not in PHYSICAL_ALLOWED[kind]]
    if wrong:
        raise InputError(f'{_names(wrong)} do not apply to case {CASE_LABELS[kind]} (it takes '
                         f'{_names(PHYSICAL_ALLOWED[kind])})')
    inputs = {n: options.get(n) for n in PHYSICAL_ALLOWED[kind]}
    inputs.update(n=options.get('n'), damping_mode=mode,
                  direction=options.get('direction') or 'horizontal')
    crane, force, notes = from_physical(kind, inputs)
    # Freeze the chosen defaults so that build(**changes) keeps them.
    a = crane.absorber
    if kind == 'below':
        inputs['absorber_length'], inputs['absorber_damping'] = a.length, a.damping
    if kind == 'tri_pendulum':
        inputs['arm_length'], inputs['absorber_damping'] = a.arm_length, a.damping
    if inputs['n'] is None:
        inputs['force_frequency'] = force.frequency
    inputs['force_amplitude'] = force.amplitude
    return CaseSpec(kind, 'physical', inputs, crane, force, notes)


def _groups_spec(kind, options, given, mode):
    """Return the :class:`CaseSpec` of a crane in paper groups (defaults per kind, gamma)."""
    allowed = GROUPS[kind] + SCALE
    wrong = [n for n in given if n not in allowed]
    if wrong:
        raise InputError(f'{_names(wrong)} do not apply to case {CASE_LABELS[kind]} (it takes '
                         f'{_names(allowed)})')
    values = dict(GROUP_DEFAULTS[kind])
    if options.get('lam') is not None:
        values.pop('f1', None)
    values.update({n: options[n] for n in given})
    if values.get('lam') is not None and values.get('f1') is not None:
        raise InputError('give --f1 or --lam, not both')
    values.setdefault('length', 20.0)
    values.setdefault('total_mass', 1000.0)
    values['damping_mode'] = mode
    values['direction'] = options.get('direction') or 'follower'
    notes = []
    if kind == 'tri_pendulum' and values.get('gamma') is None:
        values['gamma'] = _corrected_gamma(values['mu'], values['eta'])
        notes.append(f'gamma = {values["gamma"]:.5g} from the corrected Den Hartog rule')
    spec = CaseSpec(kind, 'groups', values, notes=notes)
    spec.crane, spec.force = spec.build()
    return spec


def _corrected_gamma(mu, eta):
    """Return the compact root gamma of the corrected Den Hartog rule (Case III)."""
    from crane_absorber import tuning   # scipy: only when the default is needed

    mu = check_range('mu', mu, 0.0, 1.0 / 3.0, True, True)
    eta = check_positive('eta', eta)
    roots = tuning.gamma_roots('corrected', mu, eta)
    if not roots:
        raise InputError(f'--gamma is needed: the corrected Den Hartog rule has no real '
                         f'gamma at eta = {eta:g} (eta_lim = '
                         f'{tuning.corrected_eta_limit(mu):.4g} for mu = {mu:g})')
    return roots[0]


def absorber_fit(crane):
    """
    Return a warning (text) for each way the absorber does not fit the crane it hangs on.

    The criterion is the model's geometry (docs/model.md). A tri-pendulum (Case III) turns on
    a bearing at the hub H, which hangs the cable length l below the suspension point O: its
    lower arm h1 points down along th2, its side arms h2 point 120 degrees from it, their
    tips h2 cos 60 = h2/2 above H. Side arms with h2/2 >= l reach O: the absorber cannot
    hang there at all. An absorber taller than its cable, h1 + h2/2 > l, is not the
    cage-mounted device of the model (eta = l/h2 is the paper's ratio of the cable to the
    absorber's size): it is flagged too. Case I puts the absorber on the cable, L1 + L2 =
    L, and Case II hangs it below the payload (its best length is about the cable's): the
    cable bounds neither.
    """
    a = crane.absorber
    if crane.kind != 'tri_pendulum':
        return []
    length = crane.payload.cable_length
    top = a.side_arm_length / 2.0
    if top >= length:
        return [f'the side arms (h2 = {a.side_arm_length:.4g} m) reach {top:.4g} m above the '
                f'cage, at or above the suspension point {length:.4g} m up the cable: this '
                'tri-pendulum cannot hang there']
    if a.arm_length + top > length:
        return [f'the tri-pendulum is taller than its cable: h1 + h2/2 = '
                f'{a.arm_length + top:.4g} m (arm h1 = {a.arm_length:.4g} m below the cage, '
                f'the side arms {top:.4g} m above it) > l = {length:.4g} m: out of the '
                "model's cage-mounted absorber (raise eta = l/h2 or shorten the arms)"]
    return []


def parse_values(text_values, name):
    """Return the floats of a --vary list (InputError naming the option and the value)."""
    out = []
    for text in text_values:
        try:
            out.append(check_finite(name, text))
        except ParameterError:
            raise InputError(f'{option_name(name)} value {text!r} is not a finite '
                             'number') from None
    return out


# --------------------------------------------------------------------------------------------
# Warnings


def warning_lines(warnings):
    """Return the ``WARNING:`` lines of a study's warnings (texts)."""
    return [f'WARNING: {text}' for text in warnings]


def unsteady_warning(count, settle, measure):
    """
    Return the warning of a sweep's unsteady steps with its remedy (None for none).

    A step is unsteady when its per-period peaks or its state still drift after the
    settling and the re-measurements (:mod:`crane_absorber.studies.continuation`): its
    amplitude is a transient's. More settling periods per step cure it.
    """
    if not count:
        return None
    return (f'{count} unsteady steps: their amplitudes are still settling after {settle:g} '
            f'periods and the re-measurements; raise --settle (e.g. --settle {2 * settle:g}) '
            f'or --measure (now {measure}); a lightly damped crane needs more')


OVER_THE_TOP = math.pi
"""A swing amplitude beyond this (180 deg, rad) went over the top of its pivot."""


def over_the_top_warning(body, count, cure, what='steps'):
    """
    Return the warning of amplitudes beyond :data:`OVER_THE_TOP` (None for none).

    A pendulum that swings more than 180 degrees went over the top: it rotates about its
    pivot, and its "amplitude" (many revolutions, in the thousands of degrees) is no swing.
    ``body``: 'payload' or 'absorber'; ``count``: how many of the command's ``what``;
    ``cure``: the command's remedy (e.g. 'a smaller --f1').
    """
    if not count:
        return None
    return (f'the {body} went over the top ({count} {what} beyond 180 deg): the force is '
            f"beyond what the model can carry and these amplitudes only count the {body}'s "
            f'revolutions; {cure}')


def progress_bar(label, forced, stream):
    """Return a :class:`crane_absorber.progress.ProgressBar`: on a TTY, or always if forced."""
    from crane_absorber.progress import ProgressBar

    return ProgressBar(label, stream=stream, enabled=True if forced else None)
