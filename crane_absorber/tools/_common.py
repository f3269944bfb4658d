"""
Option parsing and output handling shared by the study commands (sweep, map, descent, tune).

Every command describes a crane in one of two ways:

- **paper groups** (``--mu --eta --gamma --d1 --d2 --f1/--lam --n``, rates in units of the
  reference frequency Omega, with the scale ``--length`` m and ``--total-mass`` kg), built
  by :func:`crane_absorber.studies.maps.groups_builder` for ``--case none|1|2|3``;
- **physical units** (``--payload-mass --cable-length --absorber-mass --arm-mass ...``, SI),
  built directly.

Mixing the two is an error. :func:`build_case` returns a :class:`CaseSpec` with the crane,
its side force and a builder that rebuilds it with some inputs changed (what ``--vary`` and
the map axes use). Outputs go to ``--out DIR`` (default ``out/<command>/``) as
``<name>.csv`` and ``<name>.png``; an existing output is only replaced with ``--force``.
"""

import argparse
from dataclasses import dataclass, field
import json
import math
from pathlib import Path

from crane_absorber import model
from crane_absorber.errors import InputError  # noqa: F401 (re-exported for the tools)
from crane_absorber.studies import maps

GROUPS = ('mu', 'eta', 'gamma', 'd1', 'd2', 'f1', 'lam', 'n')
"""Paper group options (dest names)."""

SCALE = ('length', 'total_mass')
"""Scale of a crane given in groups: l (m) and m_t (kg)."""

PHYSICAL = ('payload_mass', 'cable_length', 'payload_damping', 'absorber_mass',
            'payload_drop', 'absorber_length', 'arm_mass', 'arm_length', 'side_arm_length',
            'absorber_damping', 'force_amplitude', 'force_frequency')
"""Physical options (dest names), SI."""

GROUP_DEFAULTS = {
    'none': {'d1': 0.05, 'f1': 0.002, 'n': 1.0},
    '1': {'mu': 0.5, 'eta': 1.0, 'd1': 0.05, 'd2': 0.05, 'f1': 0.002, 'n': 1.0},
    '2': {'mu': 0.05, 'eta': 1.0, 'd1': 0.05, 'd2': 0.1, 'f1': 0.002, 'n': 1.0},
    '3': {'mu': 0.05, 'eta': 10.0, 'd1': 0.05, 'd2': 0.04, 'f1': 0.002, 'n': 1.0},
}
"""Default groups per case (Case III: the paper's section 5; gamma from the corrected rule)."""

PHYSICAL_REQUIRED = {
    'none': ('payload_mass', 'cable_length'),
    '1': ('payload_mass', 'cable_length', 'absorber_mass', 'payload_drop'),
    '2': ('payload_mass', 'cable_length', 'absorber_mass'),
    '3': ('payload_mass', 'cable_length', 'arm_mass', 'side_arm_length'),
}

PHYSICAL_ALLOWED = {
    'none': ('payload_mass', 'cable_length', 'payload_damping', 'force_amplitude',
             'force_frequency'),
    '1': ('payload_mass', 'cable_length', 'payload_damping', 'absorber_mass', 'payload_drop',
          'absorber_damping', 'force_amplitude', 'force_frequency'),
    '2': ('payload_mass', 'cable_length', 'payload_damping', 'absorber_mass',
          'absorber_length', 'absorber_damping', 'force_amplitude', 'force_frequency'),
    '3': ('payload_mass', 'cable_length', 'payload_damping', 'arm_mass', 'arm_length',
          'side_arm_length', 'absorber_damping', 'force_amplitude', 'force_frequency'),
}

DESIGN_FRACTION = 0.002
"""Default side force of a physical crane, as a fraction of the suspended weight m_t g."""


def finite_float(text):
    """argparse type: a finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'{text!r} is not finite')
    return value


def positive_int(text):
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
    if value < 1:
        raise argparse.ArgumentTypeError(f'{text!r} is not >= 1')
    return value


def option_name(dest):
    """'cable_length' -> '--cable-length'."""
    return '--' + dest.replace('_', '-')


# --------------------------------------------------------------------------------------------
# Options


def new_parser(name, doc):
    """An argparse parser for command ``name`` whose help is the module docstring ``doc``."""
    doc = doc.strip()
    return argparse.ArgumentParser(prog=name, description=doc.split('\n\n')[0],
                                   epilog=doc.split('\n\n', 1)[1],
                                   formatter_class=argparse.RawDescriptionHelpFormatter)


def parse_command_args(parser, argv):
    """Parse ``argv`` into the keyword arguments of a study command (``--out`` → out_dir)."""
    args = vars(parser.parse_args(argv))
    args['out_dir'] = args.pop('out')
    return args


def add_case_options(parser, default_case='3', cases=maps.CASES):
    """Add --case, the paper-group, scale and physical options and the force options."""
    parser.add_argument('--case', default=default_case, choices=cases,
                        help="none: the payload alone; 1: absorber on the cable above the "
                             "payload; 2: absorber hung below the payload; 3: tri-pendulum "
                             "on the payload's cage (default %(default)s)")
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
                   help=f'side force, N (default {DESIGN_FRACTION} m_t g)')
    p.add_argument('--force-frequency', type=finite_float,
                   help='side-force frequency, rad/s (default Omega)')
    parser.add_argument('--damping-mode', default='absolute', choices=model.DAMPING_MODES,
                        help="absorber damping on its absolute angle (the paper's, default) or "
                             'in the hub bearing (relative)')
    parser.add_argument('--direction', choices=model.FORCE_DIRECTIONS,
                        help='side force perpendicular to the cable (follower, the paper; '
                             'default with groups) or horizontal (wind; default with physical '
                             'units)')


def add_output_options(parser, command, plot_option=False):
    """Add --out, --force, --json and --progress (and --no-plot with ``plot_option``)."""
    if plot_option:
        parser.add_argument('--no-plot', dest='plot', action='store_false',
                            help='write the CSV only')
    parser.add_argument('--out', default=None, metavar='DIR',
                        help=f'output directory (default out/{command}/)')
    parser.add_argument('--force', action='store_true', help='replace existing outputs')
    parser.add_argument('--json', dest='json_output', action='store_true',
                        help='print a JSON result on stdout')
    parser.add_argument('--progress', action='store_true',
                        help='draw the progress bar on stderr even when it is not a terminal')


def add_integration_options(parser, settle, measure, steps):
    """Add --settle, --measure and --steps-per-period."""
    parser.add_argument('--settle', type=finite_float, default=settle,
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
    case : str
        'none', '1', '2' or '3'.
    mode : str
        'groups' or 'physical'.
    inputs : dict
        The complete inputs of :meth:`build` (groups and scale, or physical fields), with
        the choices (damping_mode, direction).
    crane : Crane
    force : SideForce
    notes : list of str
        What was chosen for the user (e.g. gamma from the corrected rule).

    """

    case: str
    mode: str
    inputs: dict
    crane: model.Crane = None
    force: model.SideForce = None
    notes: list = field(default_factory=list)

    def build(self, **changes):
        """(crane, force) with some inputs changed (names of :attr:`inputs`)."""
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
            return maps.groups_builder(self.case)(**_group_kwargs(self.case, values))
        return _physical_crane(self.case, values)[:2]

    def names(self):
        """The input names :meth:`build` and the map axes accept."""
        if self.mode == 'groups':
            return tuple(k for k in maps.CASE_GROUPS[self.case] + SCALE
                         if k != 'lam' or 'lam' in self.inputs)
        return PHYSICAL_ALLOWED[self.case] + ('n',)

    def builder(self):
        """``builder(**inputs) -> (crane, force)`` for :func:`crane_absorber.studies.maps.steady_map`."""
        def build(**changes):
            return self.build(**changes)
        build.case = self.case
        return build

    def groups(self):
        """The paper groups of the crane (Crane.groups() plus n and f1)."""
        out = self.crane.groups()
        omega = out['omega']
        r = self.crane.reduce()
        out['n'] = self.force.frequency / omega
        out['f1'] = self.force.amplitude / (r.hub_mass * self.crane.gravity)
        out['total_mass'] = r.hub_mass
        return out

    def as_groups(self):
        """The same crane as a groups :class:`CaseSpec` (scale kept)."""
        if self.mode == 'groups':
            return self
        g = self.groups()
        inputs = {k: g[k] for k in maps.CASE_GROUPS[self.case] if k in g and k != 'lam'}
        inputs.update(length=g['length'], total_mass=g['total_mass'],
                      damping_mode=self.inputs['damping_mode'],
                      direction=self.inputs['direction'])
        if self.case == 'none':
            inputs.update(length=self.crane.payload.cable_length)
        spec = CaseSpec(self.case, 'groups', inputs, notes=list(self.notes))
        spec.crane, spec.force = spec.build()
        return spec

    def describe(self):
        """One line: the case and its groups (and SI sizes)."""
        g = self.groups()
        names = {'none': 'payload alone', '1': 'Case I (absorber on the cable)',
                 '2': 'Case II (absorber below the payload)', '3': 'Case III (tri-pendulum)'}
        keys = [k for k in ('mu', 'gamma', 'eta', 'd1', 'd2', 'f1', 'n') if k in g
                and not (k == 'd2' and self.case == 'none')]
        text = ', '.join(f'{k} = {g[k]:.4g}' for k in keys)
        r = self.crane.reduce()
        return (f'{names[self.case]}: {text} (L = {g["length"]:.4g} m, m_t = {r.hub_mass:.4g} '
                f'kg, Omega = {g["omega"]:.4g} rad/s, force {self.force.amplitude:.4g} N '
                f'{self.force.direction}, damping {self.inputs["damping_mode"]})')


def _group_kwargs(case, values):
    keys = maps.CASE_GROUPS[case] + SCALE + ('damping_mode', 'direction')
    kwargs = {k: values[k] for k in keys if values.get(k) is not None}
    if case == 'none':
        kwargs.pop('damping_mode', None)
    return kwargs


def _tuned_default(crane, name):
    """Corrected Den Hartog value of the absorber's geometry field (and its damping)."""
    from crane_absorber import tuning

    tuned = tuning.den_hartog_tuning(crane, 'corrected').crane
    return getattr(tuned.absorber, name), tuned.absorber.damping


def _physical_crane(case, v):
    """(crane, force, notes) from physical inputs."""
    notes = []
    for name in PHYSICAL_REQUIRED[case]:
        if v.get(name) is None:
            raise InputError(f'missing {option_name(name)} (physical units for case {case} '
                             f'need {", ".join(option_name(n) for n in PHYSICAL_REQUIRED[case])})')
    payload = model.Payload(v['payload_mass'], v['cable_length'], v.get('payload_damping') or 0.0)
    mode = v['damping_mode']
    c2 = v.get('absorber_damping')
    if case == 'none':
        crane = model.Crane(payload)
    elif case == '1':
        crane = model.Crane(payload, model.CableAbsorber(v['absorber_mass'], v['payload_drop'],
                                                         c2 or 0.0, mode))
    elif case == '2':
        length = v.get('absorber_length')
        crane = model.Crane(payload, model.HangingAbsorber(v['absorber_mass'],
                                                           length or v['cable_length'],
                                                           c2 or 0.0, mode))
        if length is None:
            length, tuned_c2 = _tuned_default(crane, 'length')
            notes.append(f'absorber length L2 = {length:.4g} m from the corrected Den Hartog '
                         'rule')
            if c2 is None:
                c2 = tuned_c2
                notes.append(f'absorber damping c2 = {c2:.4g} N m s/rad from Den Hartog')
            crane = crane.with_absorber(length=length, damping=c2)
    else:
        h2 = v['side_arm_length']
        h1 = v.get('arm_length')
        crane = model.Crane(payload, model.TriPendulum(v['arm_mass'], h1 or h2 * (1.0 + 3 ** 0.5),
                                                       h2, c2 or 0.0, mode))
        if h1 is None:
            h1, tuned_c2 = _tuned_default(crane, 'arm_length')
            notes.append(f'arm length h1 = {h1:.4g} m from the corrected Den Hartog rule')
            if c2 is None:
                c2 = tuned_c2
                notes.append(f'absorber damping c2 = {c2:.4g} N m s/rad from Den Hartog')
            crane = crane.with_absorber(arm_length=h1, damping=c2)
    omega = crane.groups()['omega']
    amplitude = v.get('force_amplitude')
    if amplitude is None:
        amplitude = DESIGN_FRACTION * crane.reduce().hub_mass * crane.gravity
    frequency = v.get('force_frequency')
    if v.get('n') is not None:
        if frequency is not None:
            raise InputError('give --n or --force-frequency, not both')
        frequency = v['n'] * omega
    if frequency is None:
        frequency = omega
    force = model.SideForce(amplitude, frequency, 0.0, v['direction'])
    return crane, force, notes


def build_case(options, allow_physical=True):
    """
    A :class:`CaseSpec` from parsed options (a dict of dest names).

    Raises
    ------
    InputError
        Groups mixed with physical options, options of another case, missing inputs.
    crane_absorber.model.ModelError
        Values out of range (the model's own checks).

    """
    case = maps.check_case(options.get('case', '3'))
    physical = [n for n in PHYSICAL if options.get(n) is not None]
    groups = [n for n in GROUPS + SCALE if options.get(n) is not None]
    if physical and not allow_physical:
        raise InputError('this command takes paper groups only')
    if physical and [n for n in groups if n != 'n']:
        raise InputError('give either paper groups (' + ', '.join(map(option_name, groups))
                         + ') or physical units (' + ', '.join(map(option_name, physical))
                         + '), not both')
    mode = options.get('damping_mode') or 'absolute'
    model.check_choice('damping_mode', mode, model.DAMPING_MODES)
    if physical:
        wrong = [n for n in physical if n not in PHYSICAL_ALLOWED[case]]
        if wrong:
            raise InputError(', '.join(map(option_name, wrong)) + f' do not apply to case '
                             f'{case} (it takes ' + ', '.join(map(option_name,
                                                                PHYSICAL_ALLOWED[case])) + ')')
        inputs = {n: options.get(n) for n in PHYSICAL_ALLOWED[case]}
        inputs.update(n=options.get('n'), damping_mode=mode,
                      direction=options.get('direction') or 'horizontal')
        crane, force, notes = _physical_crane(case, inputs)
        # Freeze the chosen defaults so that build(**changes) keeps them.
        a = crane.absorber
        if case == '2':
            inputs['absorber_length'], inputs['absorber_damping'] = a.length, a.damping
        if case == '3':
            inputs['arm_length'], inputs['absorber_damping'] = a.arm_length, a.damping
        if inputs['n'] is None:
            inputs['force_frequency'] = force.frequency
        inputs['force_amplitude'] = force.amplitude
        return CaseSpec(case, 'physical', inputs, crane, force, notes)
    allowed = maps.CASE_GROUPS[case] + SCALE
    wrong = [n for n in groups if n not in allowed]
    if wrong:
        raise InputError(', '.join(map(option_name, wrong)) + f' do not apply to case {case} '
                         '(it takes ' + ', '.join(map(option_name, allowed)) + ')')
    values = dict(GROUP_DEFAULTS[case])
    if options.get('lam') is not None:
        values.pop('f1', None)
    values.update({n: options[n] for n in groups})
    if values.get('lam') is not None and values.get('f1') is not None:
        raise InputError('give --f1 or --lam, not both')
    values.setdefault('length', 20.0)
    values.setdefault('total_mass', 1000.0)
    values['damping_mode'] = mode
    values['direction'] = options.get('direction') or 'follower'
    notes = []
    if case == '3' and values.get('gamma') is None:
        from crane_absorber import tuning

        mu = model.check_range('mu', values['mu'], 0.0, 1.0 / 3.0, True, True)
        eta = model.check_positive('eta', values['eta'])
        roots = tuning.gamma_roots('corrected', mu, eta)
        if not roots:
            raise InputError(f'--gamma is needed: the corrected Den Hartog rule has no real '
                             f'gamma at eta = {eta:g} (eta_lim = '
                             f'{tuning.corrected_eta_limit(mu):.4g} for mu = {mu:g})')
        values['gamma'] = roots[0]
        notes.append(f'gamma = {roots[0]:.5g} from the corrected Den Hartog rule')
    spec = CaseSpec(case, 'groups', values, notes=notes)
    spec.crane, spec.force = spec.build()
    return spec


def parse_values(text_values, name):
    """Floats of a --vary list."""
    out = []
    for text in text_values:
        try:
            value = float(text)
        except ValueError:
            raise InputError(f'{option_name(name)} value {text!r} is not a number') from None
        if not math.isfinite(value):
            raise InputError(f'{option_name(name)} value {text!r} is not finite')
        out.append(value)
    return out


# --------------------------------------------------------------------------------------------
# Outputs


def output_paths(directory, command, names, force):
    """
    Paths of the outputs ``names`` (file names) in ``directory``; refuse to overwrite.

    Raises
    ------
    InputError
        An output exists and ``force`` is False, or the directory cannot be created.

    """
    directory = Path(directory if directory is not None else Path('out') / command)
    paths = {name: directory / name for name in names}
    existing = [str(p) for p in paths.values() if p.exists()]
    if existing and not force:
        what = 'exists' if len(existing) == 1 else 'exist'
        raise InputError(f'{", ".join(existing)} {what} already: use --force to replace '
                         'or --out DIR for another directory')
    if directory.exists() and not directory.is_dir():
        raise InputError(f'--out {directory}: exists and is not a directory')
    return paths


def make_directory(path):
    """Create the output directory (parents too)."""
    try:
        Path(path).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f'cannot create the output directory {path}: {exc}') from None


def _cell(value):
    if isinstance(value, str):
        return value if ',' not in value and '"' not in value else '"' + value.replace(
            '"', '""') + '"'
    if isinstance(value, (bool,)):
        return str(int(value))
    if isinstance(value, int):
        return str(value)
    number = float(value)
    if not math.isfinite(number):
        return 'nan' if math.isnan(number) else ('inf' if number > 0 else '-inf')
    return f'{number:.10g}'


def write_csv(path, columns):
    """Write columns (name -> sequence, all the same length) as CSV with a header row."""
    names = list(columns)
    length = {len(columns[n]) for n in names}
    if len(length) > 1:
        raise ValueError(f'columns of different lengths: {sorted(length)}')
    rows = zip(*(columns[n] for n in names))
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(','.join(names) + '\n')
        for row in rows:
            stream.write(','.join(_cell(v) for v in row) + '\n')
    return path


def clean(value):
    """A JSON-safe copy: NaN/inf -> None, numpy scalars and arrays -> Python, tuples -> lists."""
    try:
        import numpy as np
    except ImportError:   # pragma: no cover - numpy is a dependency
        np = None
    if np is not None:
        if isinstance(value, np.ndarray):
            return clean(value.tolist())
        if isinstance(value, np.generic):
            return clean(value.item())
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def print_json(doc, out):
    """Print a JSON document (NaN as null)."""
    print(json.dumps(clean(doc), indent=2), file=out)


def progress_bar(label, forced, stream):
    """A :class:`crane_absorber.progress.ProgressBar`: on a TTY, or always if ``forced``."""
    from crane_absorber.progress import ProgressBar

    return ProgressBar(label, stream=stream, enabled=True if forced else None)
