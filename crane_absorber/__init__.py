"""
Passive sway mitigation of crane payloads with pendulum absorbers.

The Python API: the main entry points of the sub-packages, under one name::

    import crane_absorber as ca
    crane, force = ca.case2_from_groups(mu=0.05, eta=1.0, d2=0.1)
    ca.linearize(crane).modes()[0]           # natural frequencies, rad/s
    ca.hinf_optimum(crane).performance       # the H-infinity tuning's peaks over the band

Build a crane
    :class:`Crane` with its :class:`Payload` and absorber (:class:`CableAbsorber`,
    :class:`HangingAbsorber`, :class:`TriPendulum`, :class:`ArmAbsorber`, :class:`Arm`,
    :class:`NoAbsorber`) and a :class:`SideForce`; from the paper's groups
    (:func:`case1_from_groups`, :func:`case2_from_groups`, :func:`case3_from_groups`,
    :func:`baseline_from_groups`, :func:`from_groups` by kind) or from SI values
    (:func:`from_fields`; :func:`from_physical` with the free geometry tuned).
Linearise and frequency responses
    :func:`linearize` (a :class:`LinearModel`: ``modes()``, ``payload_frf(omega)``),
    :func:`performance` (exact peaks over a band at the design force).
Tune
    :func:`den_hartog_tuning`, :func:`hinf_optimum`, :func:`numerical_optimum`,
    :func:`critical_damping`, :func:`evaluate` (each a :class:`Tuning`); :func:`retune`
    to a new cable length and its :func:`schedule`.
Studies
    :func:`sweep` (up and down frequency continuation; :func:`continuation` on parameter
    sets), :func:`steady_map` (a map over two inputs), :func:`descent` (hoisting with a
    frozen and a retuned absorber).
Bags
    :func:`open_bag`, :func:`analyze_bag`.
Errors
    :class:`CraneAbsorberError`, the base of everything the package raises on purpose, with
    :class:`ParameterError` and :class:`TuningError`.

Every function of a crane accepts a :class:`Crane` or the ``(Crane, SideForce)`` pair the
constructors return. The names resolve on first use (``import crane_absorber`` imports none
of the sub-packages, so neither numpy nor rclpy); each is the very object of its home module
(``crane_absorber.linearize is crane_absorber.linear.linearize``), and ``HOMES`` says where
that is. ``from crane_absorber import *`` resolves them all, the bag layer (rclpy) included.
The full reference is ``docs/api.md``.
"""


def _version():
    """Return package.xml's <version> beside a source tree, else the installed distribution's."""
    import pathlib
    import re
    try:
        manifest = (pathlib.Path(__file__).resolve().parents[1] / 'package.xml').read_text()
    except OSError:
        manifest = ''
    found = re.search(r'<name>crane_absorber</name>.*?<version>([^<]+)</version>', manifest,
                      re.DOTALL)
    if found:
        return found.group(1).strip()
    from importlib import metadata
    try:
        return metadata.version(__name__)
    except metadata.PackageNotFoundError:
        return '0+unknown'


# ``__version__`` (package.xml's <version>, its one place: setup.py reads it there too) is
# computed on first use, like the exported names: the bare import stays free of pathlib, re
# and importlib.metadata (the sim's start-up signal hook imports this package while the
# interpreter starts).

HOMES = {
    # build a crane
    'Arm': 'model', 'ArmAbsorber': 'model', 'CableAbsorber': 'model', 'Crane': 'model',
    'HangingAbsorber': 'model', 'NoAbsorber': 'model', 'Payload': 'model',
    'SideForce': 'model', 'TriPendulum': 'model', 'baseline_from_groups': 'model',
    'case1_from_groups': 'model', 'case2_from_groups': 'model', 'case3_from_groups': 'model',
    'from_fields': 'cases', 'from_groups': 'cases', 'from_physical': 'tuning.physical',
    # linearise, frequency responses
    'LinearModel': 'linear', 'linearize': 'linear',
    'Performance': 'tuning.spectrum', 'performance': 'tuning.spectrum',
    # tune
    'Tuning': 'tuning.results', 'evaluate': 'tuning.results',
    'critical_damping': 'tuning.rules', 'den_hartog_tuning': 'tuning.rules',
    'hinf_optimum': 'tuning.hinf', 'numerical_optimum': 'tuning.numerical',
    'Schedule': 'tuning.retuning', 'retune': 'tuning.retuning', 'schedule': 'tuning.retuning',
    # studies
    'Continuation': 'studies.continuation', 'continuation': 'studies.continuation',
    'sweep': 'studies.continuation', 'MapResult': 'studies.maps', 'steady_map': 'studies.maps',
    'DescentResult': 'studies.descent', 'descent': 'studies.descent',
    # bags
    'open_bag': 'bags.reader', 'Analysis': 'bags.analysis', 'analyze_bag': 'bags.analysis',
    # errors
    'CraneAbsorberError': 'errors', 'ParameterError': 'errors', 'TuningError': 'errors',
}
"""``{exported name: its home module below crane_absorber}``, imported on first use."""

__all__ = sorted(HOMES)


def __getattr__(name):
    """Import an exported name from its home module on first use (PEP 562)."""
    if name == '__version__':
        globals()[name] = value = _version()
        return value
    home = HOMES.get(name)
    if home is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    import importlib
    value = getattr(importlib.import_module(f'{__name__}.{home}'), name)
    globals()[name] = value
    return value


def __dir__():
    """List the exported names with what the module holds already (PEP 562)."""
    return sorted(set(globals()) | set(__all__) | {'__version__'})
