"""
What a study's chunk runs through, here and on a Dask worker, and the workers' identity.

:func:`call_chunk_on_worker` (through :func:`call_chunk_with` and :func:`call_chunk`) and
:func:`worker_identity` travel to the workers by their qualified names
(``crane_absorber.worker_calls.<name>``): a worker must import this module as it is here,
which :func:`compare_workers` checks by :func:`source_digest`. A chunk that raises an error of
the package comes back as a :class:`Failure` (no exception is pickled).

No dask, no matplotlib, no rclpy. A core module: it imports only
:mod:`~crane_absorber.errors` and :mod:`~crane_absorber.kernels` of the package. Its names are
also those of :mod:`crane_absorber.execution`, where they were first.
"""

from dataclasses import dataclass
import functools
import hashlib
import os
import platform

from crane_absorber import kernels
from crane_absorber.errors import ClusterError, CraneAbsorberError, cut


NAMED_LIMIT = 3
"""Workers named in a message about the workers (then 'and N more')."""

REASON_LIMIT = 300
"""Longest error text of a failed chunk in a :class:`ChunkError`, characters."""


@dataclass(frozen=True)
class Failure:
    """
    A chunk that raised an error of the package: what and, if known, at which of its points.

    Attributes
    ----------
    kind : str
        The exception's class name.
    message : str
        Its message, at most :data:`REASON_LIMIT` characters.
    point : int or None
        Index of the failing point inside the chunk (``exc.point`` when the chunk function
        located it), else None.

    """

    kind: str
    message: str
    point: object = None


def call_chunk(function, args):
    """Return ``function(*args)``, or a :class:`Failure` for a CraneAbsorberError."""
    try:
        return function(*args)
    except CraneAbsorberError as exc:
        return Failure(type(exc).__name__, cut(exc, REASON_LIMIT), getattr(exc, 'point', None))


def call_chunk_with(function, shared, args):
    """Return :func:`call_chunk` of ``function(*shared, *args)`` (shared: sent once)."""
    return call_chunk(function, tuple(shared) + tuple(args))


def call_chunk_on_worker(function, shared, args):
    """
    Return ``(source, worker, result)``: :func:`call_chunk_with` and who computed it.

    ``source`` is :func:`source_digest` of the crane_absorber that ran the chunk and
    ``worker`` the address of the Dask worker (None outside one): a chunk computed by other
    code, e.g. on a worker that joined after :meth:`DaskExecutor.check_workers`, is caught
    by the result it sends back.
    """
    try:
        from distributed import get_worker

        worker = get_worker().address
    except (ImportError, ValueError):
        worker = None
    return source_digest(), worker, call_chunk_with(function, shared, args)


def tree_digest(root):
    """
    Return a digest of the Python source under the folder ``root`` (16 hex digits).

    The relative path and the bytes of every ``.py`` file, in path order: two copies of the
    same code give the same digest wherever they lie.
    """
    files = []
    for folder, dirs, names in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d != '__pycache__')
        files += [os.path.join(folder, n) for n in names if n.endswith('.py')]
    digest = hashlib.sha256()
    for path in sorted(files, key=lambda f: os.path.relpath(f, root)):
        digest.update(os.path.relpath(path, root).replace(os.sep, '/').encode() + b'\0')
        with open(path, 'rb') as stream:
            digest.update(stream.read() + b'\0')
    return digest.hexdigest()[:16]


@functools.lru_cache(maxsize=1)
def source_digest():
    """Return :func:`tree_digest` of crane_absorber as imported in this process (once)."""
    import crane_absorber

    return tree_digest(os.path.dirname(os.path.abspath(crane_absorber.__file__)))


def worker_identity():
    """
    Return what a study's results depend on in this process (run on every worker at connect).

    crane_absorber's version, source digest (:func:`source_digest`) and folder, and the
    versions of Python and of the numeric libraries (numba None when it is missing or the
    kernels are off: the numpy path runs).
    """
    import crane_absorber
    import numpy
    import scipy

    return {'crane_absorber': crane_absorber.__version__, 'source': source_digest(),
            'folder': os.path.dirname(os.path.abspath(crane_absorber.__file__)),
            'python': platform.python_version(), 'numpy': numpy.__version__,
            'scipy': scipy.__version__,
            'numba': kernels.numba_version() if kernels.available() else None}


IDENTITY_WARNED = ('python', 'numpy', 'scipy', 'numba')
"""Parts of :func:`worker_identity` that may differ between here and a worker, with a
warning: the results may then differ from this process's in the last bits."""


def _reason(exc):
    """Return an exception as ``Kind: text`` (only the text of Dask's plain Exception)."""
    kind = type(exc).__name__
    return cut(exc) if kind == 'Exception' else f'{kind}: {cut(exc)}'


def _named(workers):
    """Return up to :data:`NAMED_LIMIT` worker addresses, then how many more."""
    workers = sorted(workers)
    shown = ', '.join(workers[:NAMED_LIMIT])
    more = len(workers) - NAMED_LIMIT
    return shown + (f' and {more} more' if more > 0 else '')


def compare_workers(here, identities):
    """
    Return the warnings about the workers' :func:`worker_identity` against ``here``.

    Parameters
    ----------
    here : dict
        :func:`worker_identity` of this process.
    identities : dict
        Worker address -> its identity, or the exception its call raised (a worker that
        cannot import crane_absorber cannot even load the function).

    Raises
    ------
    ClusterError
        A worker cannot run crane_absorber's chunks, or runs other crane_absorber code.

    """
    broken = {w: r for w, r in identities.items() if not isinstance(r, dict)}
    if broken:
        reason = broken[min(broken)]
        raise ClusterError(f'{len(broken)} of {len(identities)} workers cannot run '
                           f"crane_absorber's chunks ({_named(broken)}): "
                           f'{_reason(reason)}; install the same '
                           f'crane_absorber {here["crane_absorber"]} on every worker')
    other = {w: r for w, r in identities.items()
             if (r.get('crane_absorber'), r.get('source')) !=
             (here['crane_absorber'], here['source'])}
    if other:
        worker, theirs = sorted(other.items())[0]
        raise ClusterError(
            f'{len(other)} of {len(identities)} workers run other crane_absorber code than '
            f'this process ({_named(other)}): {worker} has {theirs.get("crane_absorber")} '
            f'(source {theirs.get("source")}) in {cut(theirs.get("folder"), 120)}, here '
            f'{here["crane_absorber"]} (source {here["source"]}) in '
            f'{cut(here["folder"], 120)}: install the same code on every worker')
    notes = []
    for part in IDENTITY_WARNED:
        differ = {w: r.get(part) for w, r in identities.items() if r.get(part) != here[part]}
        if differ:
            seen = ', '.join(sorted({str(v) for v in differ.values()}))
            notes.append(f'{len(differ)} of {len(identities)} workers have {part} {seen}, '
                         f'this process {here[part]} ({_named(differ)}): results may differ '
                         "from this process's in the last bits")
    return notes


__all__ = ['Failure', 'IDENTITY_WARNED', 'NAMED_LIMIT', 'REASON_LIMIT', 'call_chunk',
           'call_chunk_on_worker', 'call_chunk_with', 'compare_workers', 'source_digest',
           'tree_digest', 'worker_identity']
