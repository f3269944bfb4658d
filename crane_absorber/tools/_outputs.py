"""
Where the study commands write: the output folder, its manifest, the CSV tables and JSON.

Outputs go to ``--out DIR`` (default ``out/<command>/``) as ``<name>.csv`` and
``<name>.png``. In the default directory a command replaces what it wrote there itself
before (recorded in :data:`MANIFEST`, with each file's size and time, so a file changed
since is not one of them); any other existing output, and any existing output in an
explicit ``--out``, is only replaced with ``--force``. :mod:`crane_absorber.tools._common`
re-exports every name here.
"""

import json
import math
import os
from pathlib import Path

from crane_absorber.errors import InputError


MANIFEST = '.written.json'
"""
The file in a command's default output directory that records what each command wrote
there: ``{command: {file name: {"size": bytes, "mtime_ns": ns}}}``.
"""


class OutputPaths(dict):
    """
    The paths of a command's outputs by file name (a dict), and where they go.

    ``managed``: the default directory, where :func:`record_outputs` keeps the
    :data:`MANIFEST`.
    """

    def __init__(self, paths, directory, command, managed):
        super().__init__(paths)
        self.directory, self.command, self.managed = directory, command, managed


def _manifest(directory):
    """Return the manifest of ``directory`` ({} when it is missing or unreadable)."""
    try:
        doc = json.loads((Path(directory) / MANIFEST).read_text(encoding='utf-8'))
    except (OSError, ValueError):
        return {}
    return doc if isinstance(doc, dict) else {}


def _stamp(path):
    """Return what the manifest records of a file: its size and modification time."""
    info = Path(path).stat()
    return {'size': info.st_size, 'mtime_ns': info.st_mtime_ns}


def _written_here(path, recorded):
    """Return True if ``path`` is the file the manifest entry ``recorded`` describes."""
    try:
        return isinstance(recorded, dict) and _stamp(path) == {
            k: recorded.get(k) for k in ('size', 'mtime_ns')}
    except OSError:
        return False


def output_paths(directory, command, names, force):
    """
    Paths of the outputs ``names`` (file names) in ``directory``; refuse to overwrite.

    ``directory`` None is the command's default, ``out/<command>/``: there an output the
    same command wrote before (its :data:`MANIFEST` entry, unchanged since) is replaced
    without ``force``. Call this after every other check of the arguments.

    Returns
    -------
    OutputPaths

    Raises
    ------
    InputError
        An output exists, is not the command's own in its default directory and ``force``
        is False; or ``directory`` is not a directory.

    """
    managed = directory is None
    directory = Path(directory if directory is not None else Path('out') / command)
    if directory.exists() and not directory.is_dir():
        raise InputError(f'--out {directory}: exists and is not a directory')
    paths = OutputPaths({name: directory / name for name in names}, directory, command,
                        managed)
    own = _manifest(directory).get(command, {}) if managed else {}
    own = own if isinstance(own, dict) else {}
    existing = [str(p) for name, p in paths.items()
                if p.exists() and not _written_here(p, own.get(name))]
    if existing and not force:
        what = 'exists' if len(existing) == 1 else 'exist'
        whose = (f' (not written by {command} here, or changed since)' if managed else '')
        raise InputError(f'{", ".join(existing)} {what} already{whose}: use --force to '
                         'replace or --out DIR for another directory')
    return paths


def record_outputs(paths):
    """
    Record the written files of ``paths`` (an :class:`OutputPaths`) in the :data:`MANIFEST`.

    Only in the command's default directory; files not (yet) written are left out. A
    manifest that cannot be written leaves the outputs as they are (the next run then asks
    for ``--force``).
    """
    if not getattr(paths, 'managed', False):
        return
    doc = _manifest(paths.directory)
    own = doc.get(paths.command)
    own = dict(own) if isinstance(own, dict) else {}
    for name, path in paths.items():
        if Path(path).is_file():
            own[name] = _stamp(path)
    doc[paths.command] = own
    target = Path(paths.directory) / MANIFEST
    partial = target.with_name(target.name + '.part')
    try:
        partial.write_text(json.dumps(doc, indent=1, sort_keys=True) + '\n', encoding='utf-8')
        os.replace(partial, target)
    except OSError:
        partial.unlink(missing_ok=True)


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


def _rows(columns, names):
    """Return the CSV lines of columns (name -> sequence, all the same length)."""
    length = {len(columns[n]) for n in names}
    if len(length) > 1:
        raise ValueError(f'columns of different lengths: {sorted(length)}')
    cells = [[_cell(v) for v in columns[n]] for n in names]
    return ''.join(','.join(row) + '\n' for row in zip(*cells))


def write_csv(path, columns):
    """Write columns (name -> sequence, all the same length) as CSV with a header row."""
    names = list(columns)
    text = _rows(columns, names)
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(','.join(names) + '\n')
        stream.write(text)
    return path


class CsvStream:
    """
    A CSV written a block of rows at a time, as :func:`write_csv` writes it at once.

    The rows go to ``path`` + ``.part``, renamed to ``path`` by :meth:`finish`; a stream
    closed without :meth:`finish` (an error, Ctrl-C) removes the partial file, so that
    ``path`` is only ever a whole table.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.partial = self.path.with_name(self.path.name + '.part')
        self.names = None
        self.stream = open(self.partial, 'w', encoding='utf-8')

    def write(self, columns):
        """Append the rows of ``columns`` (the first block's names are the header)."""
        if self.names is None:
            self.names = list(columns)
            self.stream.write(','.join(self.names) + '\n')
        elif list(columns) != self.names:
            raise ValueError(f'columns {list(columns)} after {self.names}')
        self.stream.write(_rows(columns, self.names))

    def finish(self):
        """Close the file and give it its name; return the path."""
        self.stream.close()
        os.replace(self.partial, self.path)
        return self.path

    def close(self):
        """Close and remove the partial file if :meth:`finish` was not called."""
        if not self.stream.closed:
            self.stream.close()
            self.partial.unlink(missing_ok=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def clean(value):
    """Return a JSON-safe copy: NaN/inf -> None, numpy -> Python, tuples -> lists."""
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
