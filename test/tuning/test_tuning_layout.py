"""The tuning package's structure: no private names across modules, modules kept small."""

import ast
import pathlib

import crane_absorber

PACKAGE = pathlib.Path(crane_absorber.__file__).parent
FILES = sorted((PACKAGE / 'tuning').glob('*.py')) + [PACKAGE / 'tools' / 'tune.py']
TOOLS_SHARED = {p.stem for p in (PACKAGE / 'tools').glob('_*.py') if p.stem != '__init__'}


def _crane_imports(tree):
    """Return {local name: module} of the crane_absorber modules a file imports."""
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or '').startswith('crane_absorber'):
            for alias in node.names:
                out[alias.asname or alias.name] = f'{node.module}.{alias.name}'
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith('crane_absorber'):
                    out[alias.asname or alias.name.split('.')[0]] = alias.name
    return out


def test_no_private_name_crosses_a_module():
    crossing = []
    for path in FILES:
        tree = ast.parse(path.read_text())
        modules = _crane_imports(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or '').startswith(
                    'crane_absorber'):
                # tools._common, _exits, ... are the tools' shared modules (not names of
                # another module).
                crossing += [f'{path.name}: {a.name}' for a in node.names
                             if a.name.startswith('_') and a.name not in TOOLS_SHARED]
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in modules and node.attr.startswith('_')
                    and not node.attr.startswith('__')):
                crossing.append(f'{path.name}: {node.value.id}.{node.attr}')
    assert crossing == []


def test_modules_are_small():
    sizes = {path.name: len(path.read_text().splitlines()) for path in FILES}
    assert max(sizes.values()) <= 800, sizes
