"""
Covariance-driven stochastic subspace identification (SSI-cov) of one output channel.

For an output y driven by unmeasured broadband excitation (wind), the correlations
R_k = E[y_{j+k} y_j] of a linear system x_{j+1} = A x_j + w_j, y_j = C x_j + v_j are
R_k = C A^(k-1) G (k >= 1). Stacked in the block Toeplitz matrix T[a, b] = R_(i+a-b)
(a, b = 0 .. i-1, lags 1 .. 2i-1, so that the measurement noise in R_0 stays out) they
factor as T = O Gamma; the SVD T = U S V^T gives the observability matrix
O = U_n S_n^(1/2) of each model order n, A from its shift invariance
(O_up A = O_down, least squares) and C = O[0]. The poles mu of A give
lambda = ln(mu) fs, the frequency |lambda| / 2 pi and the damping ratio -Re(lambda) / |lambda|.

Correlations are computed once by FFT (biased-free: divided by n - k). Poles are computed
for the orders ``2, 4, .., max_order`` (the stabilisation diagram); a pole is *stable* when
the order below has one within :data:`STABLE_FREQUENCY` in frequency and
:data:`STABLE_DAMPING` in damping ratio, with a damping ratio in (0, :data:`MAX_DAMPING`).
Stable poles are clustered by frequency (:data:`CLUSTER_WIDTH`); a cluster is a mode when
it holds stable poles from at least :data:`MIN_SHARE` of the orders. Its frequency and
damping ratio are the medians over the cluster.

Intervals: the record is cut into ``segments`` equal parts, each identified alone with the
same block rows and orders; the parts' estimates of a mode (the nearest cluster within
5 %) spread by s, and the interval of the whole record's estimate is +- t_(0.975, K-1)
s / sqrt(K) (batch means: the variance of an estimate from a record K times longer is K
times smaller). With fewer than 3 parts holding the mode, the spread of the cluster over
the model orders is used instead (an interval of the method, not of the noise: too narrow).
"""

import math

from crane_absorber.identification.results import Mode
import numpy as np
import scipy.stats

STABLE_FREQUENCY = 0.01
STABLE_DAMPING = 0.2
MAX_DAMPING = 0.3
CLUSTER_WIDTH = 0.01
MIN_SHARE = 0.3


def correlations(y, lags):
    """R_k, k = 0 .. lags, of ``y`` (mean removed) by FFT, divided by n - k."""
    y = np.asarray(y, dtype=float) - np.mean(y)
    n = len(y)
    size = 1 << int(math.ceil(math.log2(2 * n)))
    spec = np.fft.rfft(y, size)
    full = np.fft.irfft(spec.real ** 2 + spec.imag ** 2, size)[:lags + 1]
    return full / (n - np.arange(lags + 1))


def poles(r, rate, rows, orders):
    """
    Poles of each model order from correlations ``r`` (lags 0 .. 2 rows - 1 at least).

    Returns
    -------
    list of (order, frequency ndarray, damping ndarray, variance ndarray)
        The poles of positive frequency; ``variance`` is each mode's share of R_0
        (its correlation extrapolated to lag 0), in units^2.

    """
    index = rows + np.arange(rows)[:, None] - np.arange(rows)[None, :]
    toeplitz = r[index]
    u, s, vt = np.linalg.svd(toeplitz)
    out = []
    for n in orders:
        root = np.sqrt(s[:n])
        obs = u[:, :n] * root
        ctrl = root[:, None] * vt[:n]
        a = np.linalg.lstsq(obs[:-1], obs[1:], rcond=None)[0]
        c = obs[0]
        g = ctrl[:, -1]
        mu, psi = np.linalg.eig(a)
        keep = np.abs(mu) > 1e-12
        mu, psi = mu[keep], psi[:, keep]
        lam = np.log(mu) * rate
        pos = lam.imag > 0
        chi = np.linalg.solve(psi, g.astype(complex)) if psi.shape[0] == psi.shape[1] \
            else np.linalg.lstsq(psi, g.astype(complex), rcond=None)[0]
        share = 2.0 * ((c @ psi) * chi / mu).real
        lam, share = lam[pos], share[pos]
        out.append((n, np.abs(lam) / (2 * math.pi), -lam.real / np.abs(lam), share))
    return out


def stabilisation(diagram):
    """Flat arrays ``{'order', 'frequency', 'damping_ratio', 'variance', 'stable'}``."""
    rows = {'order': [], 'frequency': [], 'damping_ratio': [], 'variance': [], 'stable': []}
    previous = None
    for n, f, z, v in diagram:
        for fk, zk, vk in zip(f, z, v):
            stable = False
            if previous is not None and 0 < zk < MAX_DAMPING:
                pf, pz = previous
                near = np.abs(pf - fk) <= STABLE_FREQUENCY * fk
                stable = bool(np.any(near & (np.abs(pz - zk) <= STABLE_DAMPING * zk)))
            rows['order'].append(n)
            rows['frequency'].append(fk)
            rows['damping_ratio'].append(zk)
            rows['variance'].append(vk)
            rows['stable'].append(stable)
        previous = (f, z)
    return {k: np.array(v) for k, v in rows.items()}


def clusters(diagram_rows, orders, band):
    """``[(frequency, damping, variance, members)]`` of the clusters of stable poles."""
    stable = diagram_rows['stable'] & (diagram_rows['frequency'] >= band[0]) \
        & (diagram_rows['frequency'] <= band[1])
    f = diagram_rows['frequency'][stable]
    z = diagram_rows['damping_ratio'][stable]
    v = diagram_rows['variance'][stable]
    order = np.argsort(f)
    f, z, v = f[order], z[order], v[order]
    found, start = [], 0
    for k in range(1, len(f) + 1):
        if k == len(f) or f[k] - f[start] > CLUSTER_WIDTH * f[start]:
            if k - start >= max(2, MIN_SHARE * (len(orders) - 1)):
                found.append((float(np.median(f[start:k])), float(np.median(z[start:k])),
                              float(np.median(v[start:k])), (f[start:k], z[start:k])))
            start = k
    return found


def identify(y, rate, max_modes=2, band=None, rows=None, max_order=None, segments=8):
    """
    SSI-cov of one channel.

    Parameters
    ----------
    y : ndarray
        Uniform samples (output only).
    rate : float
        Sampling rate, Hz.
    max_modes : int
        Most modes returned (the largest shares of the variance).
    band : (float, float), optional
        Frequencies a mode may have, Hz (default: 0 .. 0.45 rate).
    rows : int, optional
        Block rows i (default: 3 periods of the band's lower edge, at least 20).
    max_order : int, optional
        Largest model order (default: min(rows, 24)).
    segments : int
        Parts of the record for the intervals.

    Returns
    -------
    modes : list of Mode
    diagram : dict
        :func:`stabilisation`'s arrays of the whole record.

    """
    band = band or (0.0, 0.45 * rate)
    if rows is None:
        low = band[0] if band[0] > 0 else 0.05 * rate
        rows = int(max(20, math.ceil(3.0 * rate / low)))
    rows = int(min(rows, len(y) // 4))
    max_order = int(min(max_order or 24, rows))
    orders = list(range(2, max_order + 1, 2))
    diagram = poles(correlations(y, 2 * rows), rate, rows, orders)
    rows_all = stabilisation(diagram)
    found = clusters(rows_all, orders, band)
    found.sort(key=lambda c: -c[2])
    found = [c for c in found if c[2] > 0][:max_modes]
    parts = _segment_estimates(y, rate, rows, orders, band, segments, found)
    modes = []
    for k, (f, z, v, (fs, zs)) in enumerate(found):
        pf = np.array([p[k][0] for p in parts if p[k] is not None])
        pz = np.array([p[k][1] for p in parts if p[k] is not None])
        if len(pf) >= 3:
            q = scipy.stats.t.ppf(0.975, len(pf) - 1) / math.sqrt(len(pf))
            df, dz = q * pf.std(ddof=1), q * pz.std(ddof=1)
        else:
            q = scipy.stats.t.ppf(0.975, max(len(fs) - 1, 1))
            df, dz = q * fs.std(ddof=1), q * zs.std(ddof=1)
        df, dz = float(df), float(dz)
        modes.append(Mode(f, z, math.sqrt(2.0 * v), (f - df, f + df), (z - dz, z + dz),
                          'ssi'))
    return modes, rows_all


def _segment_estimates(y, rate, rows, orders, band, segments, found):
    """Per part of the record: per found mode ``(frequency, damping)`` or None."""
    out = []
    size = len(y) // segments
    if size < 8 * rows or not found:
        return out
    for j in range(segments):
        part = y[j * size:(j + 1) * size]
        mine = clusters(stabilisation(poles(correlations(part, 2 * rows), rate, rows,
                                            orders)), orders, band)
        row = []
        for f, _, _, _ in found:
            near = [c for c in mine if abs(c[0] - f) <= 0.05 * f]
            row.append(min(near, key=lambda c: abs(c[0] - f))[:2] if near else None)
        out.append(row)
    return out
