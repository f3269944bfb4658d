"""
The error tree is total: the package raises its own errors, all defined in errors.py.

Read from the source with ``ast``: no ``raise`` of a builtin exception outside the short
allowlist of private control flow below, no exception class defined outside
``crane_absorber/errors.py`` (but the private ones listed), and the validators used from
``crane_absorber.errors`` only. Then a few calls per converted module: each refusal is a
``CraneAbsorberError`` and still the builtin its callers catch.
"""

import ast
import builtins
import functools
import importlib
import inspect
from pathlib import Path
import pkgutil

import crane_absorber
from crane_absorber import errors
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / 'crane_absorber'

BUILTIN_EXCEPTIONS = frozenset(
    name for name, value in vars(builtins).items()
    if inspect.isclass(value) and issubclass(value, BaseException))

ALLOWED_RAISES = {
    ('__init__.py', '__getattr__', 'AttributeError'):
        "the package's lazy names (PEP 562): hasattr and from-imports of submodules need it",
    ('bags/writer.py', '_DurableFile.write', 'OSError'):
        'the private file of BagWriter: the writer turns its OSError into BagWriteError',
    ('cluster.py', '_within', 'TimeoutError'):
        'private bounded call: every caller catches it (ClusterError or asks again)',
    ('cluster.py', '_handshake.probe', 'OSError'):
        'private: connect catches it and raises ClusterError',
    ('live/child.py', 'read_message', 'EOFError'):
        "the end of the child's pipe: Child.call and the child's loop catch it",
    ('live/rig.py', 'with_hoist', 'TypeError'):
        "guards the package's own parameter tuples: a bug, never an input",
    ('rhs.py', '_straight_line', 'TypeError'):
        "guards the package's own source while specialising it: a bug, never an input",
    ('spatial/vector.py', '_Flat.assign', 'TypeError'):
        "guards the package's own source while generating the spatial kernel: a bug",
    ('spatial/vector.py', '_Flat.block', 'TypeError'):
        "guards the package's own source while generating the spatial kernel: a bug",
    ('spatial/vector.py', '_Flat.expr.Sub.visit_Name', 'TypeError'):
        "guards the package's own source while generating the spatial kernel: a bug",
    ('spatial/vector.py', '_Flat.run', 'TypeError'):
        "guards the package's own source while generating the spatial kernel: a bug",
    ('spatial/vector.py', '_c_expr', 'TypeError'):
        'guards the generated expressions while writing the C reference: a bug',
    ('spatial/kernels.py', '_written_out', 'TypeError'):
        "guards the package's own source while writing out the live step: a bug",
    ('spatial/kernels.py', '_written_out.inlined', 'TypeError'):
        "guards the package's own source while writing out the live step: a bug",
    ('spatial/kernels.py', '_written_out.statements', 'TypeError'):
        "guards the package's own source while writing out the live step: a bug",
    ('spatial/kernels.py', '_versioned', 'TypeError'):
        "guards the package's own source while writing out the live step: a bug",
    ('reproduce.py', '<module>', 'SystemExit'):
        'the exit status of python -m crane_absorber.reproduce',
    ('studies/map_chunks.py', 'MapChunks.__getitem__', 'IndexError'):
        'the sequence protocol: IndexError ends the iteration over the chunks',
    ('tools/_outputs.py', '_rows', 'ValueError'):
        "the commands' own tables (private module): a bug, never an input",
    ('tools/_outputs.py', 'CsvStream.write', 'ValueError'):
        "the commands' own tables (private module): a bug, never an input",
}
"""``(file under crane_absorber/, function, builtin) -> why``: the only builtin raises."""

ALLOWED_CLASSES = {
    ('bags/fast_reader.py', '_IndexUnusable'):
        'private: the fast reader falls back to the plain reader on it, in the same function',
    ('cluster.py', '_NoHandshake'):
        'private: connect catches it and raises ClusterError',
}
"""``(file under crane_absorber/, class) -> why``: the only exception classes outside errors."""

MOVED = [('crane_absorber.live.child', 'ChildDied'),
         ('crane_absorber.live.retune', 'RetunePending'),
         ('crane_absorber.ros.overrides', 'OverrideError'),
         ('crane_absorber.tools.sim', 'ConfigFileError')]
"""Classes once defined in these modules, still importable there (the same class)."""

VALIDATORS = sorted(name for name, value in vars(errors).items()
                    if name.startswith('check_') and inspect.isfunction(value))


@functools.lru_cache(maxsize=None)
def parsed(folder):
    """``(path, tree)`` of every Python file under ``folder`` of the repository, parsed once."""
    return tuple((path, ast.parse(path.read_text(encoding='utf-8'), str(path)))
                 for path in sorted((ROOT / folder).rglob('*.py')))


def sources(*folders):
    """``(path, tree)`` of every Python file under ``folders`` of the repository."""
    return [item for folder in folders for item in parsed(folder)]


def package_sources():
    """``(path relative to crane_absorber/ as posix text, tree)`` of the package's files."""
    return [(path.relative_to(PACKAGE).as_posix(), tree) for path, tree in
            sources('crane_absorber')]


def scoped(tree):
    """Yield ``(qualified function or '<module>', node)`` for every node of ``tree``."""
    def walk(node, scope):
        for child in ast.iter_child_nodes(node):
            inner = scope
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                inner = f'{scope}.{child.name}' if scope else child.name
            yield inner or '<module>', child
            yield from walk(child, inner)
    yield from walk(tree, '')


def raised_builtin(node):
    """Return the builtin exception name a ``raise`` node raises, or None."""
    if not isinstance(node, ast.Raise) or node.exc is None:
        return None
    target = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
    if isinstance(target, ast.Attribute) and isinstance(target.value, ast.Name) \
            and target.value.id == 'builtins':
        target = ast.Name(target.attr)
    if isinstance(target, ast.Name) and target.id in BUILTIN_EXCEPTIONS:
        return target.id
    return None


def builtin_raises():
    """``{(file, function, builtin): [line, ...]}`` of the package."""
    found = {}
    for name, tree in package_sources():
        for scope, node in scoped(tree):
            exception = raised_builtin(node)
            if exception:
                found.setdefault((name, scope, exception), []).append(node.lineno)
    return found


def exception_classes_of(tree):
    """``{class: line}`` of the exception classes that ``tree`` defines."""
    known = set(BUILTIN_EXCEPTIONS) | {
        name for name, value in vars(errors).items()
        if inspect.isclass(value) and issubclass(value, BaseException)}
    classes = [node for node in ast.walk(tree) if isinstance(node, ast.ClassDef)]
    found = {}
    grew = True
    while grew:                      # a class may derive from one defined further down
        grew = False
        for node in classes:
            bases = {ast.unparse(base).split('.')[-1] for base in node.bases}
            if node.name not in found and (bases & (known | set(found)) or any(
                    b.endswith(('Error', 'Exception')) for b in bases)):
                found[node.name] = node.lineno
                grew = True
    return found


def exception_classes():
    """``{(file, class): line}`` of the exception classes defined in the package."""
    return {(name, cls): line for name, tree in package_sources()
            for cls, line in exception_classes_of(tree).items()}


def test_nothing_public_raises_a_builtin_exception():
    found = builtin_raises()
    offenders = [f'crane_absorber/{file}:{lines[0]} in {scope}: raise {exception}'
                 for (file, scope, exception), lines in sorted(found.items())
                 if (file, scope, exception) not in ALLOWED_RAISES]
    assert not offenders, ('raise a CraneAbsorberError subclass of crane_absorber.errors '
                           '(with the builtin as a second base where callers catch it):\n'
                           + '\n'.join(offenders))


def test_every_allowed_raise_still_exists():
    stale = sorted(set(ALLOWED_RAISES) - set(builtin_raises()))
    assert not stale, f'drop these entries of ALLOWED_RAISES: {stale}'


def test_every_exception_class_is_defined_in_errors():
    found = exception_classes()
    offenders = [f'crane_absorber/{file}:{line}: class {name}'
                 for (file, name), line in sorted(found.items())
                 if file != 'errors.py' and (file, name) not in ALLOWED_CLASSES]
    assert not offenders, ('define it in crane_absorber/errors.py (import it where it was '
                           'defined, so that the old name stays):\n' + '\n'.join(offenders))
    assert not sorted(set(ALLOWED_CLASSES) - set(found)), 'stale ALLOWED_CLASSES entries'
    assert all(name.startswith('_') for _, name in ALLOWED_CLASSES)


def test_the_source_scan_sees_what_it_must_refuse():
    """The scan itself: a raise of a builtin and an exception class are found."""
    tree = ast.parse('class Late(Early):\n    pass\n\n\nclass Early(KeyError):\n    pass\n\n\n'
                     'def f():\n    raise ValueError("x")\n\n\n'
                     'def g():\n    raise builtins.OSError\n')
    assert [(scope, raised_builtin(node)) for scope, node in scoped(tree)
            if raised_builtin(node)] == [('f', 'ValueError'), ('g', 'OSError')]
    assert sorted(exception_classes_of(tree)) == ['Early', 'Late']
    assert {('errors.py', 'CraneAbsorberError'), ('errors.py', 'ChildDied'),
            ('bags/fast_reader.py', '_IndexUnusable')} <= set(exception_classes())


def test_moved_classes_keep_their_old_names():
    for module, name in MOVED:
        assert getattr(importlib.import_module(module), name) is getattr(errors, name)


def test_no_second_definition_of_an_exception_class_at_run_time():
    """Every exception class a module of the package holds is errors' (or private)."""
    offenders = []
    for info in pkgutil.walk_packages(crane_absorber.__path__, 'crane_absorber.'):
        try:
            module = importlib.import_module(info.name)
        except ImportError:          # rclpy or matplotlib missing: the ast scan still checks
            continue
        for attr, value in vars(module).items():
            if (inspect.isclass(value) and issubclass(value, BaseException)
                    and value.__module__.startswith('crane_absorber')
                    and value.__module__ != 'crane_absorber.errors'
                    and not value.__name__.startswith('_')):
                offenders.append(f'{info.name}.{attr} ({value.__module__})')
    assert not offenders, offenders


def test_validators_are_used_from_errors_only():
    offenders = []
    for path, tree in sources('crane_absorber', 'test', 'bench'):
        where = path.relative_to(ROOT).as_posix()
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and node.attr in VALIDATORS
                    and isinstance(node.value, ast.Name) and node.value.id != 'errors'):
                offenders.append(f'{where}:{node.lineno}: {node.value.id}.{node.attr}')
            if (isinstance(node, ast.ImportFrom) and node.module != 'crane_absorber.errors'
                    and any(alias.name in VALIDATORS for alias in node.names)):
                offenders.append(f'{where}:{node.lineno}: from {node.module} import ...')
            if (isinstance(node, ast.FunctionDef) and node.name in VALIDATORS
                    and where != 'crane_absorber/errors.py'):
                offenders.append(f'{where}:{node.lineno}: def {node.name}')
    assert not offenders, ('import the validators from crane_absorber.errors:\n'
                           + '\n'.join(offenders))
    from crane_absorber import model       # model checks with them: the same functions
    kept = {name: vars(model)[name] for name in VALIDATORS if name in vars(model)}
    assert kept and all(value is getattr(errors, name) for name, value in kept.items())


def refusals():
    """``(call, CraneAbsorberError subclass, builtin)``: one refusal per converted module."""
    from crane_absorber import amplitude
    from crane_absorber.bags import cdr, qos
    from crane_absorber.bags.recorder import Recorder
    from crane_absorber.ros import wire
    return [
        (lambda: amplitude.rms([0.0, 1.0], [0.0]), errors.SignalError, ValueError),
        (lambda: amplitude.PeakEnvelope(1.0).update_many([1.0, 0.5], [0.0, 0.0]),
         errors.SignalError, ValueError),
        (lambda: amplitude.steady_amplitude([0.0, 1.0], [0.0, 1.0], period=0.1,
                                            method='mean'), errors.ParameterError, ValueError),
        (lambda: cdr.parse_joint_state(b'\x01\x02\x03'), errors.CdrError, ValueError),
        (lambda: qos.qos_profile_dict({'depth': -1}), errors.BagOptionError, ValueError),
        (lambda: qos.qos_profile_dict({'deadline': 'soon'}), errors.BagOptionError,
         ValueError),
        (lambda: Recorder(queue_size=0), errors.BagOptionError, ValueError),
        (lambda: wire.sentinel('f', 0), errors.CdrError, ValueError),
    ]


@pytest.mark.parametrize('index', range(8))
def test_refusals_are_crane_absorber_errors_and_their_old_builtin(index):
    call, kind, builtin = refusals()[index]
    with pytest.raises(kind) as refused:
        call()
    assert isinstance(refused.value, errors.CraneAbsorberError)
    assert isinstance(refused.value, builtin)


def test_bag_layer_refusals_are_bag_errors():
    assert issubclass(errors.BagOptionError, errors.BagError)
    assert issubclass(errors.BagOptionError, errors.ParameterError)
    assert issubclass(errors.CdrError, errors.BagError)
    assert issubclass(errors.ChunkDamageError, errors.CorruptBagError)
    assert issubclass(errors.MissingDependencyError, errors.ConfigError)
    assert issubclass(errors.MissingDependencyError, RuntimeError)


def test_bag_writer_options_are_refused_before_anything_is_written(tmp_path):
    from crane_absorber.bags.writer import BagWriter
    for options, name in (({'chunk_size': 5}, 'chunk_size'), ({'flush_period': 0}, 'flush'),
                          ({'compression': 'rar'}, 'compression')):
        with pytest.raises(errors.BagOptionError, match=name) as refused:
            BagWriter(tmp_path / name, **options)
        assert isinstance(refused.value, ValueError)
        assert not (tmp_path / name).exists()


def test_new_errors_survive_pickling():
    import pickle
    made = [errors.BagOptionError('chunk_size', 5, 'an integer >= 1024 bytes'),
            errors.ChunkDamageError('x.mcap', 120, 'its records fail their CRC check'),
            errors.CdrError('not a plain CDR message'), errors.SignalError('t must not ...')]
    for exc in made:
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is type(exc) and str(back) == str(exc) and vars(back) == vars(exc)
