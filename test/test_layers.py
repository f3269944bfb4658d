"""
The layers of docs/architecture.md, kept: every import runs downwards, and none in a circle.

The imports are read from the source with ``ast``, every ``import`` statement of a module:
at module level and inside functions (a lazy import is an import all the same), relative or
absolute. An import of the package's module ``a.b`` counts as an edge to ``a.b`` (and
``from a import b`` to ``a.b`` when ``b`` is a module, else to ``a``); the implicit import of
a parent package's ``__init__`` does not count (a package imports its own modules).
"""

import ast
import functools
import importlib
import pathlib

import pytest

PACKAGE_ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = PACKAGE_ROOT / 'crane_absorber'

CORE_MODULES = ('', 'amplitude', 'batch', 'cases', 'cluster', 'dynamics', 'errors', 'execution',
                'integrate', 'kernels', 'linear', 'model', 'progress', 'rhs', 'worker_calls')
"""The top-level modules of the core ('': the package's own ``__init__``); ``spatial/`` too."""

LAYERS = ('core', 'identification', 'tuning', 'studies', 'live', 'bags', 'plotting', 'report',
          'ros', 'tools')
"""The layers of the picture, from the bottom up (docs/architecture.md, *Layers*)."""

MAY_IMPORT = {
    'core': {'core'},
    'identification': {'core'},
    'tuning': {'core'},
    'studies': {'core', 'tuning'},
    'live': {'core', 'identification', 'tuning'},
    'bags': {'core'},
    'plotting': {'core', 'identification', 'tuning', 'studies', 'bags'},
    'report': {'core', 'tuning', 'studies', 'plotting'},
    'ros': {'core', 'identification', 'live', 'bags'},
    'tools': set(LAYERS),
}
"""The layers each layer's modules may import besides their own (the paragraph *Imports only
run downwards*)."""

ALLOWED_EDGES = {
    ('studies.descent', 'live.rig'): 'the descent study steps the one time-domain engine',
    ('studies.descent', 'live.hoist'): "the descent study plans the engine's hoist",
    ('studies.descent', 'live.retune'): 'the descent study hands the engine its retune grid',
    ('spatial.directional', 'studies.directional'):
        'the old name of the wind-heading study, the same module object (see ALIASES)',
}
"""``(importer, imported) -> why``: the only imports across layers outside MAY_IMPORT."""

ALIASES = {
    'spatial.directional': 'studies.directional',
    'studies.execution': 'execution',
}
"""Old names kept importable: ``alias -> module``, the very same module object."""

NEVER_BELOW_STUDIES = ('live.settings', 'live.engine', 'ros')
"""What no study reaches through its imports, however indirectly (module or package)."""

ALLOWED_CYCLES = {}
"""``frozenset of modules -> why``: the only import cycles (none)."""


def module_name(path):
    """Return the dotted name of a source file below ``crane_absorber`` ('': __init__)."""
    parts = list(path.relative_to(PACKAGE).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts = parts[:-1]
    return '.'.join(parts)


@functools.lru_cache(maxsize=None)
def modules():
    """Return ``{name: path}`` of every module of the package."""
    return {module_name(p): p for p in sorted(PACKAGE.rglob('*.py'))}


def _relative(name, is_package, node):
    """Return the absolute dotted name (below ``crane_absorber``) of a relative import."""
    parts = name.split('.') if name else []
    base = parts if is_package else parts[:-1]
    base = base[:len(base) - (node.level - 1)]
    return '.'.join(base + ([node.module] if node.module else []))


def _inside(name):
    """Return the dotted name without ``crane_absorber``, or None for another package."""
    if name == 'crane_absorber':
        return ''
    if name.startswith('crane_absorber.'):
        return name[len('crane_absorber.'):]
    return None


def imports_of(name):
    """Return ``{(imported module, line)}`` of a module: every import statement in it."""
    path = modules()[name]
    tree = ast.parse(path.read_text(encoding='utf-8'), filename=str(path))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target = _inside(alias.name)
                if target is not None:
                    found.add((target, node.lineno))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = _relative(name, path.name == '__init__.py', node)
            else:
                base = _inside(node.module or '')
                if base is None:
                    continue
            for alias in node.names:
                sub = f'{base}.{alias.name}' if base else alias.name
                found.add((sub if sub in modules() else base, node.lineno))
    return found


@functools.lru_cache(maxsize=None)
def graph():
    """Return ``{module: {imported module: first line}}``, self-imports left out."""
    edges = {}
    for name in modules():
        out = {}
        for target, line in sorted(imports_of(name), key=lambda e: e[1]):
            assert target in modules(), f'{name}:{line} imports crane_absorber.{target}: none'
            if target != name:
                out.setdefault(target, line)
        edges[name] = out
    return edges


def layer_of(name):
    """Return the layer of a module (``reproduce`` is the report's command: tools)."""
    top = name.split('.')[0]
    if top in CORE_MODULES or top == 'spatial':
        return 'core'
    if top == 'reproduce':
        return 'tools'
    assert top in LAYERS, f'crane_absorber.{name} is in no layer of the picture'
    return top


def cycles(edges):
    """Return the strongly connected components (Tarjan) of more than one module."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []
    counter = 0
    for root in edges:
        if root in index:
            continue
        work = [(root, iter(edges[root]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(edges[child])))
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
                if low[node] == index[node]:
                    component = set()
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.add(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        found.append(frozenset(component))
    return found


def test_every_module_is_in_a_layer_and_every_import_resolves():
    names = modules()
    assert {'execution', 'batch', 'studies.steady', 'spatial.steady', 'tuning.curves'} <= set(
        names), sorted(names)
    layers = {layer_of(n) for n in graph()}
    assert layers == set(LAYERS), layers


def test_no_import_runs_up():
    upward = []
    for name, out in graph().items():
        mine = layer_of(name)
        for target, line in out.items():
            theirs = layer_of(target)
            if theirs == mine or theirs in MAY_IMPORT[mine]:
                continue
            if (name, target) not in ALLOWED_EDGES:
                upward.append(f'crane_absorber/{modules()[name].relative_to(PACKAGE)}:{line}: '
                              f'{name} ({mine}) imports {target} ({theirs})')
    assert not upward, '\n'.join(upward)


def test_every_allowed_edge_is_still_there():
    stale = [edge for edge in ALLOWED_EDGES if edge[1] not in graph().get(edge[0], {})]
    assert not stale, stale


def test_no_modules_import_each_other_in_a_cycle():
    found = cycles(graph())
    assert not [sorted(c) for c in found if c not in ALLOWED_CYCLES], found
    assert all(c in found for c in ALLOWED_CYCLES), 'a stale ALLOWED_CYCLES entry'


def test_lazy_imports_count_and_a_lazy_import_back_is_a_cycle():
    # spatial.steady imports the kernels (the vectorised spatial one included) inside its
    # functions only.
    assert {'kernels', 'spatial.vector'} <= set(graph()['spatial.steady'])
    edges = {name: dict(out) for name, out in graph().items()}
    edges['cases']['tuning.rules'] = 0     # what cases once did in a function
    assert any({'cases', 'tuning.rules', 'tuning.geometry'} <= c for c in cycles(edges))


def test_no_study_reaches_the_node_or_the_live_settings():
    edges = graph()
    seen, todo = set(), [n for n in edges if layer_of(n) == 'studies']
    while todo:
        name = todo.pop()
        for target in edges[name]:
            if target not in seen:
                seen.add(target)
                todo.append(target)
    bad = sorted(n for n in seen for never in NEVER_BELOW_STUDIES
                 if n == never or n.startswith(never + '.'))
    assert not bad, bad


@pytest.mark.parametrize('alias', sorted(ALIASES))
def test_an_old_name_is_the_same_module_and_the_package_does_not_use_it(alias):
    old = importlib.import_module(f'crane_absorber.{alias}')
    new = importlib.import_module(f'crane_absorber.{ALIASES[alias]}')
    assert old is new
    users = sorted(name for name, out in graph().items() if alias in out)
    assert not users, users
