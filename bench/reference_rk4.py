"""
Reference RK4 batches of the Case III equations for the benchmarks: naive numpy and C.

Both integrate the same equations as the project (``crane_absorber.dynamics.accelerations``
for a hub with body 2, absolute damping, a follower side force on the hub, a fixed cable),
written out by hand here, independently of the project's code generator; the benchmarks
check that their final states agree with the project's.

- :func:`naive_numpy`: a plain numpy RK4 over the arrays of cranes (what a careful numpy
  programmer would write for this one case: each sin/cos once, no other inputs).
- :func:`build_c`: a C RK4 of the same equations, compiled by the system compiler
  (``cc -O3 -march=native -fopenmp``) into a shared library loaded with ctypes, with
  ``#pragma omp simd`` over the cranes of a block and ``#pragma omp parallel for`` over the
  blocks; :func:`run_c` runs it on a given number of threads. No compiler: ``build_c``
  returns ``(None, reason)`` and the benchmarks print that note.

Both do less than the project's batch: the same RK4 steps of the same equations (the
benchmarks print how far their final states are from the project's), but no peak
measurement and no divergence checks. The ratios they print are therefore on the side of
the references.
"""

import ctypes
import os
import shutil
import subprocess
import tempfile

import numpy as np

FIELDS = ('hub_mass', 'first_moment', 'inertia', 'c1', 'c2', 'gravity', 'force_amplitude',
          'force_frequency', 'length')
FLAGS = {'relative': 0.0, 'payload_on_body2': 0.0, 'follower': 1.0, 'locked': 0.0,
         'length_rate': 0.0, 'length_accel': 0.0, 'ext_fx': 0.0, 'ext_fy': 0.0,
         'accel_x': 0.0, 'accel_up': 0.0, 'force_phase': 0.0, 'payload_lever': 0.0}

C_SOURCE = r"""
#include <math.h>
#include <omp.h>
#define BLOCK 256
/* The accelerations of crane_absorber.dynamics for this case, written out. */
#define ACC(t, th1, th2, w1, w2, a1, a2) do { \
    double s1 = sin(th1), k1 = cos(th1), s2 = sin(th2), k2 = cos(th2); \
    double c = k1 * k2 + s1 * s2, s = s1 * k2 - k1 * s2; \
    double F = A * sin(w * (t)); \
    double fx = F * k1, fy = -F * s1; \
    double f1 = -S * l * s * (w2) * (w2) - m * l * (g * s1) - c1 * (w1) \
                + l * (fx * k1 - fy * s1); \
    double f2 = S * l * s * (w1) * (w1) - S * (g * s2) - c2 * (w2); \
    double m11 = m * l * l, m12 = S * l * c, det = m11 * J - m12 * m12; \
    a1 = (J * f1 - m12 * f2) / det; \
    a2 = (m11 * f2 - m12 * f1) / det; } while (0)

void rk4_batch(int n, int steps, double h, int threads, const double *restrict P,
               double *restrict x)
{
    /* P: 9 rows of n (m, S, J, c1, c2, g, A, w, l); x: 4 rows of n, updated in place. */
    omp_set_num_threads(threads);
    #pragma omp parallel for schedule(static)
    for (int b = 0; b < n; b += BLOCK) {
        int e = b + BLOCK < n ? b + BLOCK : n;
        for (int k = 0; k < steps; ++k) {
            double t = k * h, hh = 0.5 * h;
            #pragma omp simd
            for (int i = b; i < e; ++i) {
                double m = P[i], S = P[n + i], J = P[2 * n + i], c1 = P[3 * n + i];
                double c2 = P[4 * n + i], g = P[5 * n + i], A = P[6 * n + i];
                double w = P[7 * n + i], l = P[8 * n + i];
                double th1 = x[i], th2 = x[n + i], w1 = x[2 * n + i], w2 = x[3 * n + i];
                double k1a, k1b, k2a, k2b, k3a, k3b, k4a, k4b;
                ACC(t, th1, th2, w1, w2, k1a, k1b);
                double u1b = w1 + hh * k1a, u2b = w2 + hh * k1b;
                ACC(t + hh, th1 + hh * w1, th2 + hh * w2, u1b, u2b, k2a, k2b);
                double u1c = w1 + hh * k2a, u2c = w2 + hh * k2b;
                ACC(t + hh, th1 + hh * u1b, th2 + hh * u2b, u1c, u2c, k3a, k3b);
                double u1d = w1 + h * k3a, u2d = w2 + h * k3b;
                ACC(t + h, th1 + h * u1c, th2 + h * u2c, u1d, u2d, k4a, k4b);
                double sixth = h / 6.0;
                x[i] = th1 + sixth * (w1 + 2.0 * (u1b + u1c) + u1d);
                x[n + i] = th2 + sixth * (w2 + 2.0 * (u2b + u2c) + u2d);
                x[2 * n + i] = w1 + sixth * (k1a + 2.0 * (k2a + k3a) + k4a);
                x[3 * n + i] = w2 + sixth * (k1b + 2.0 * (k2b + k3b) + k4b);
            }
        }
    }
}
"""

C_FLAGS = ('-O3', '-march=native', '-fopenmp')
"""The issue's flags. gcc then fuses each sin/cos pair into sincos, which has no vector
variant, so the ``omp simd`` loop stays scalar (``-fopt-info-vec`` says so)."""

SIMD_FLAGS = C_FLAGS + ('-ffast-math', '-fno-builtin-sin', '-fno-builtin-cos')
"""Flags under which the loop over the cranes is vectorised with glibc's vector sin/cos
(libmvec, 4 doubles per AVX2 instruction): the fastest C of these equations here."""


def fits(params):
    """Return None if the batch is the system the references integrate, else the reason."""
    for name, value in FLAGS.items():
        if np.any(np.asarray(getattr(params, name)) != value):
            return f'{name} is not {value:g} everywhere'
    return None


def field_rows(params, size):
    """Return the (9, n) array of the references' fields."""
    return np.ascontiguousarray(np.array([np.broadcast_to(np.asarray(getattr(params, f),
                                                                     dtype=float),
                                                          (size,)) for f in FIELDS]))


def naive_numpy(params, x0, steps, h):
    """Plain numpy RK4 of the Case III equations over the flat batch; return the final x."""
    m, S, J, c1, c2, g, A, w, l = field_rows(params, x0.shape[0])  # noqa: E741
    m11 = m * l * l
    sin, cos = np.sin, np.cos

    def acc(t, th1, th2, w1, w2):
        s1, k1, s2, k2 = sin(th1), cos(th1), sin(th2), cos(th2)
        c = k1 * k2 + s1 * s2
        s = s1 * k2 - k1 * s2
        force = A * sin(w * t)
        fx, fy = force * k1, -force * s1
        f1 = -S * l * s * w2 * w2 - m * l * (g * s1) - c1 * w1 + l * (fx * k1 - fy * s1)
        f2 = S * l * s * w1 * w1 - S * (g * s2) - c2 * w2
        m12 = S * l * c
        det = m11 * J - m12 * m12
        return (J * f1 - m12 * f2) / det, (m11 * f2 - m12 * f1) / det

    th1, th2, w1, w2 = (np.array(x0[:, i]) for i in range(4))
    hh = 0.5 * h
    for k in range(steps):
        t = k * h
        k1a, k1b = acc(t, th1, th2, w1, w2)
        u1b, u2b = w1 + hh * k1a, w2 + hh * k1b
        k2a, k2b = acc(t + hh, th1 + hh * w1, th2 + hh * w2, u1b, u2b)
        u1c, u2c = w1 + hh * k2a, w2 + hh * k2b
        k3a, k3b = acc(t + hh, th1 + hh * u1b, th2 + hh * u2b, u1c, u2c)
        u1d, u2d = w1 + h * k3a, w2 + h * k3b
        k4a, k4b = acc(t + h, th1 + h * u1c, th2 + h * u2c, u1d, u2d)
        sixth = h / 6.0
        th1, th2, w1, w2 = (th1 + sixth * (w1 + 2.0 * (u1b + u1c) + u1d),
                            th2 + sixth * (w2 + 2.0 * (u2b + u2c) + u2d),
                            w1 + sixth * (k1a + 2.0 * (k2a + k3a) + k4a),
                            w2 + sixth * (k1b + 2.0 * (k2b + k3b) + k4b))
    return np.stack([th1, th2, w1, w2], axis=-1)


def build_c(flags=C_FLAGS):
    """
    Compile the C reference with ``flags``.

    Returns ``(library, description)``, the description naming the compiler, the flags and
    whether the compiler reports the loop over the cranes vectorised; or ``(None, reason)``
    when there is no compiler or the build fails.
    """
    compiler = next((c for c in (os.environ.get('CC'), 'cc', 'gcc', 'clang')
                     if c and shutil.which(c)), None)
    if compiler is None:
        return None, 'no C compiler found (cc, gcc, clang, $CC): C reference skipped'
    work = tempfile.mkdtemp(prefix='crane_bench_c_')
    source = os.path.join(work, 'rk4.c')
    library = os.path.join(work, 'librk4.so')
    with open(source, 'w') as stream:
        stream.write(C_SOURCE)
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
    vectorised = 'loop vectorized' in done.stderr      # the only loop that can be
    return lib, (f'{name}, {" ".join(flags)}; loop over the cranes '
                 + ('vectorised' if vectorised else 'not vectorised (scalar)'))


def run_c(lib, params, x0, steps, h, threads):
    """Run the C reference on ``threads`` threads; return the final states (n, 4)."""
    size = x0.shape[0]
    rows = field_rows(params, size)
    x = np.ascontiguousarray(x0.T.copy())
    pointer = ctypes.POINTER(ctypes.c_double)
    lib.rk4_batch(size, steps, h, threads, rows.ctypes.data_as(pointer),
                  x.ctypes.data_as(pointer))
    return x.T.copy()
