"""
Reference RK4 batch of the spatial equations in C, for ``bench/bench_spatial.py``.

The C is emitted from the same generated lines as the vectorised steady kernel
(:func:`crane_absorber.spatial.vector.c_rk4_source`: the straight-line RK4 step of the batch's
spec, generated from :func:`crane_absorber.spatial.dynamics.system` and
:func:`~crane_absorber.spatial.dynamics.solve_symmetric`), so it integrates exactly the
equations the package does; it is compiled by the system compiler at bench time into a shared
library loaded with ctypes: ``#pragma omp simd`` over the cranes of a block,
``#pragma omp parallel for`` over the blocks, libm's sin and cos at every stage, the crane
constants once per block. No compiler: :func:`build` returns ``(None, reason)`` and the bench
prints it.

Like ``reference_rk4.py`` for the planar model, the reference does less than the kernel: the
same RK4 steps, but no peak measurement and no divergence checks, so the ratio printed is on
the side of the reference. Two builds, as there: :data:`C_FLAGS` (gcc turns each sin/cos pair
into ``sincos``, which has no vector variant, so the loop stays scalar) and
:data:`SIMD_FLAGS` (vectorised with glibc's vector sin/cos, libmvec).
"""

import ctypes
import os
import shutil
import subprocess
import tempfile

from crane_absorber.spatial import vector
import numpy as np

C_FLAGS = ('-O3', '-march=native', '-fopenmp')
"""The planar reference's flags (``reference_rk4.C_FLAGS``)."""

SIMD_FLAGS = C_FLAGS + ('-ffast-math', '-fno-builtin-sin', '-fno-builtin-cos')
"""Flags under which the loop over the cranes is vectorised with libmvec's sin/cos."""


def build(spec, flags=C_FLAGS):
    """
    Compile the C reference of ``spec`` with ``flags``.

    Returns ``(library, description)``, the description naming the compiler, the flags and
    whether the compiler reports the loop over the cranes vectorised; or ``(None, reason)``.
    """
    compiler = next((c for c in (os.environ.get('CC'), 'cc', 'gcc', 'clang')
                     if c and shutil.which(c)), None)
    if compiler is None:
        return None, 'no C compiler found (cc, gcc, clang, $CC): spatial C reference skipped'
    work = tempfile.mkdtemp(prefix='crane_bench_spatial_c_')
    source = os.path.join(work, 'rk4.c')
    library = os.path.join(work, 'librk4.so')
    with open(source, 'w') as stream:
        stream.write(vector.c_rk4_source(spec))
    command = [compiler, *flags, '-fPIC', '-shared', source, '-o', library, '-lm']
    done = subprocess.run(command + ['-fopt-info-vec-optimized'], capture_output=True,
                          text=True)
    if done.returncode != 0:
        done = subprocess.run(command, capture_output=True, text=True)   # not gcc
    if done.returncode != 0:
        return None, f'{" ".join(command)} failed: {done.stderr.strip()[:300]}'
    lib = ctypes.CDLL(library)
    pointer = ctypes.POINTER(ctypes.c_double)
    lib.rk4_batch.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_int,
                              pointer, pointer]
    lib.rk4_batch.restype = None
    version = subprocess.run([compiler, '--version'], capture_output=True, text=True)
    name = (version.stdout.splitlines() or [compiler])[0]
    text = vector.c_rk4_source(spec).splitlines()
    simd = next(k for k, line in enumerate(text, 1) if 'omp simd' in line) + 1
    vectorised = any(line.startswith((f'{source}:{simd}:', f'{source}:{simd + 1}:'))
                     and 'loop vectorized' in line for line in done.stderr.splitlines())
    return lib, (f'{name}, {" ".join(flags)}; loop over the cranes '
                 + ('vectorised' if vectorised else 'not vectorised (scalar)'))


def field_rows(spec, params, size):
    """Return the (len(spec.variables), n) array of the batch's variable fields."""
    return np.ascontiguousarray(np.array([
        np.broadcast_to(np.asarray(getattr(params, f), dtype=float), (size,))
        for f in spec.variables]).reshape(len(spec.variables), size))


def run(lib, spec, params, x0, steps, h, threads):
    """Run the C reference on ``threads`` threads from ``x0`` (n, 8); return the final x."""
    size = x0.shape[0]
    rows = field_rows(spec, params, size)
    x = np.ascontiguousarray(np.array(x0, dtype=float).T)
    pointer = ctypes.POINTER(ctypes.c_double)
    lib.rk4_batch(size, int(steps), float(h), int(threads), rows.ctypes.data_as(pointer),
                  x.ctypes.data_as(pointer))
    return x.T.copy()
