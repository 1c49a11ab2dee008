"""Dryden turbulence, low-altitude model: spectra, shaping filters and their exact discretisation.

Sources: MIL-F-8785C (1980), *Flying Qualities of Piloted Airplanes*, section 3.7 (atmospheric
disturbances), and MIL-HDBK-1797 (1997), *Flying Qualities of Piloted Aircraft*, section 4.9
and its appendix, which restate the same model.

Spectra, Dryden form, one-sided in the spatial frequency ``Omega`` [rad/m] (the integral over
``0 <= Omega < inf`` is ``sigma**2``)::

    Phi_u(Omega) = sigma_u**2 * (2 L_u / pi) / (1 + (L_u Omega)**2)
    Phi_v(Omega) = sigma_v**2 * (L_v / pi) * (1 + 3 (L_v Omega)**2) / (1 + (L_v Omega)**2)**2
    Phi_w(Omega) = sigma_w**2 * (L_w / pi) * (1 + 3 (L_w Omega)**2) / (1 + (L_w Omega)**2)**2

Flying at airspeed ``V`` through the frozen field, ``omega = V Omega`` [rad/s] and
``Phi(omega) = Phi(Omega) / V`` [(m/s)^2 / (rad/s)] (:func:`dryden_psd`).

Low-altitude scales and intensities (``h`` the height above ground in ft, ``h < 1000 ft``)::

    L_w = h,         L_u = L_v = h / (0.177 + 0.000823 h)**1.2
    sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)**0.4

with ``W20`` the wind speed at 20 ft: 15 kt (light), 30 kt (moderate), 45 kt (severe). These are
the MIL-F-8785C lengths; MIL-HDBK-1797 writes ``2 L_v`` and ``2 L_w`` where MIL-F-8785C writes
``L_v`` and ``L_w`` (its lateral and vertical lengths are half these), so both give the very same
spectra. Outside the model's range the height is clamped to ``[10 ft, 1000 ft]``: below 10 ft
``L_w = h`` goes to zero, above 1000 ft the specification switches to its medium/high-altitude
model, which is not implemented here.

Shaping filters (the specification's rational forms) with ``T = L / V``, driven by white noise
of unit intensity (``E[n(t) n(t')] = delta(t - t')``, two-sided density 1, so the one-sided
output spectrum is ``|H(j omega)|**2 / pi = Phi(omega)``)::

    H_u(s) = sigma_u sqrt(2 T_u) / (1 + T_u s)
    H_v(s) = sigma_v sqrt(T_v) (1 + sqrt(3) T_v s) / (1 + T_v s)**2        (w alike)

They are the specification's ``sigma sqrt(2L / (pi V)) / (1 + (L/V) s)`` etc. for noise of unit
one-sided density, scaled by ``sqrt(pi)``. Each filter is realised in state space and
discretised exactly for the step ``dt``: ``Phi_d = expm(A dt)`` and the process-noise covariance
``Q_d = int_0^dt expm(A s) B B' expm(A' s) ds``, both from one matrix exponential (Van Loan 1978,
IEEE Trans. Autom. Control 23(3), 395-404). A sample of the discrete process is therefore an
exact sample of the continuous one at the instants ``k dt``, whatever ``dt``: its spectrum is the
Dryden spectrum folded at the sampling rate, its variance and correlation exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm

__all__ = [
    "FT_M", "KT_MPS", "LEVELS", "W20_KT", "H_MIN_FT", "H_MAX_FT", "DrydenParams",
    "low_altitude_params", "dryden_psd", "shaping_filter", "van_loan", "DiscreteDryden",
    "discrete_dryden", "propagate",
]

FT_M = 0.3048  #: one foot [m]
KT_MPS = 1852.0 / 3600.0  #: one knot [m/s]
LEVELS = ("none", "light", "moderate", "severe")
#: wind speed at 20 ft [kt] per turbulence level (MIL-F-8785C / MIL-HDBK-1797 low altitude)
W20_KT = {"none": 0.0, "light": 15.0, "moderate": 30.0, "severe": 45.0}
H_MIN_FT, H_MAX_FT = 10.0, 1000.0  #: range of the low-altitude model [ft]
AXES = ("u", "v", "w")
#: state slices of the three filters in the stacked 5-state model (u: 1 state, v, w: 2 each)
BLOCKS = (slice(0, 1), slice(1, 3), slice(3, 5))


@dataclass(frozen=True)
class DrydenParams:
    """Intensities and scale lengths of the three components (body u, v, w).

    Attributes
    ----------
    sigma_mps : tuple of float
        RMS intensities ``(sigma_u, sigma_v, sigma_w)`` [m/s].
    length_m : tuple of float
        Scale lengths ``(L_u, L_v, L_w)`` [m].
    altitude_m : float
        The height they belong to [m], after clamping to the model's range.
    """

    sigma_mps: tuple[float, float, float]
    length_m: tuple[float, float, float]
    altitude_m: float


def low_altitude_params(altitude_m: float, level: str) -> DrydenParams:
    """Scales and intensities of the low-altitude Dryden model (MIL-F-8785C section 3.7).

    Parameters
    ----------
    altitude_m : float
        Height above ground [m]; clamped to ``[10 ft, 1000 ft]`` = ``[3.048 m, 304.8 m]``.
    level : {"none", "light", "moderate", "severe"}
        Turbulence level, i.e. ``W20`` = 0, 15, 30 or 45 kt.

    Returns
    -------
    DrydenParams
        ``sigma_w = 0.1 W20``, ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)**0.4``,
        ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)**1.2`` (``h`` in ft), in SI.
    """
    if level not in W20_KT:
        raise ValueError(f"turbulence level must be one of {LEVELS}, got {level!r}")
    if not math.isfinite(altitude_m):
        raise ValueError(f"altitude_m must be finite, got {altitude_m!r}")
    h_ft = min(max(altitude_m / FT_M, H_MIN_FT), H_MAX_FT)
    k = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * W20_KT[level] * KT_MPS
    sigma_uv = sigma_w / k**0.4
    l_uv = h_ft / k**1.2 * FT_M
    return DrydenParams((sigma_uv, sigma_uv, sigma_w), (l_uv, l_uv, h_ft * FT_M), h_ft * FT_M)


def _axis(axis: str) -> int:
    if axis not in AXES:
        raise ValueError(f"axis must be one of {AXES}, got {axis!r}")
    return AXES.index(axis)


def dryden_psd(omega_rad_s: ArrayLike, axis: str, sigma_mps: float, length_m: float,
               airspeed_mps: float) -> np.ndarray:
    """One-sided temporal Dryden spectrum ``Phi(omega) = Phi(Omega = omega / V) / V``.

    Parameters
    ----------
    omega_rad_s : array_like
        Angular frequency [rad/s] (the sign is ignored).
    axis : {"u", "v", "w"}
        Longitudinal (first-order form) or lateral / vertical (second-order form).
    sigma_mps, length_m, airspeed_mps : float
        Intensity [m/s], scale length [m] and airspeed [m/s].

    Returns
    -------
    numpy.ndarray
        ``Phi(omega)`` [(m/s)^2 / (rad/s)], with ``int_0^inf Phi d omega = sigma**2``. Per hertz
        (as ``scipy.signal.welch`` reports): ``2 pi Phi(2 pi f)``.
    """
    i = _axis(axis)
    x2 = (length_m * np.abs(np.asarray(omega_rad_s, float)) / airspeed_mps) ** 2
    scale = sigma_mps**2 * length_m / (math.pi * airspeed_mps)
    if i == 0:
        return scale * 2.0 / (1.0 + x2)
    return scale * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2


def shaping_filter(
    axis: str, sigma_mps: float, length_m: float, airspeed_mps: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """State space of the Dryden shaping filter for unit-intensity white noise ``n``.

    ``u``: ``x' = -x / T + n``, ``y = sigma sqrt(2/T) x``. ``v``, ``w`` (controllable canonical
    form of ``sigma sqrt(T) (1 + sqrt(3) T s) / (1 + T s)**2``): ``x1' = x2``,
    ``x2' = -x1 / T**2 - 2 x2 / T + n``, ``y = sigma sqrt(T) (x1 + sqrt(3) T x2) / T**2``.
    ``T = L / V`` [s].

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B, C, P)`` with ``x' = A x + B n``, ``y = C x`` and ``P`` the stationary state
        covariance, ``A P + P A' + B B' = 0``: ``T / 2`` for u, ``diag(T**3 / 4, T / 4)`` for v
        and w (so that ``C P C' = sigma**2``).
    """
    i = _axis(axis)
    tau = length_m / airspeed_mps
    if i == 0:
        return (np.array([[-1.0 / tau]]), np.array([[1.0]]),
                np.array([[sigma_mps * math.sqrt(2.0 / tau)]]), np.array([[tau / 2.0]]))
    a = np.array([[0.0, 1.0], [-1.0 / tau**2, -2.0 / tau]])
    c = sigma_mps * math.sqrt(tau) / tau**2 * np.array([[1.0, math.sqrt(3.0) * tau]])
    return a, np.array([[0.0], [1.0]]), c, np.diag([tau**3 / 4.0, tau / 4.0])


def van_loan(a: np.ndarray, b: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of ``x' = A x + B n`` (``n`` unit-intensity white noise) for ``dt``.

    Van Loan (1978): with ``M = [[-A, B B'], [0, A']] dt`` and ``E = expm(M)``,
    ``Phi_d = E22'`` and ``Q_d = Phi_d E12``.

    Returns
    -------
    tuple of numpy.ndarray
        ``(Phi_d, Q_d)``: ``x[k+1] = Phi_d x[k] + w[k]``, ``w[k] ~ N(0, Q_d)``.
    """
    n = a.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n], m[:n, n:], m[n:, n:] = -a, b @ b.T, a.T
    e = expm(m * dt_s)
    phi = e[n:, n:].T
    q = phi @ e[:n, n:]
    return phi, 0.5 * (q + q.T)


def _factor(q: np.ndarray) -> np.ndarray:
    """``G`` with ``G G' = q`` (Cholesky; symmetric square root if ``q`` is barely definite)."""
    try:
        return np.linalg.cholesky(q)
    except np.linalg.LinAlgError:
        w, v = np.linalg.eigh(q)
        return v * np.sqrt(np.clip(w, 0.0, None))


@dataclass(frozen=True)
class DiscreteDryden:
    """The three filters stacked (5 states), exact for one step, in normalised states.

    The states are scaled so that their stationary covariance is the identity in every altitude
    band: ``x[k+1] = phi x[k] + noise_gain z[k]`` with ``z[k] ~ N(0, I5)``, gust (body u, v, w)
    ``= output x[k]``, and ``phi phi' + noise_gain noise_gain' = I``. A change of band thus keeps
    the state's distribution stationary.
    """

    params: DrydenParams
    airspeed_mps: float
    dt_s: float
    phi: np.ndarray  #: (5, 5) state transition, block diagonal
    noise_gain: np.ndarray  #: (5, 5) factor of the process-noise covariance
    output: np.ndarray  #: (3, 5) states to gusts [m/s]


def discrete_dryden(params: DrydenParams, airspeed_mps: float, dt_s: float) -> DiscreteDryden:
    """The exact discrete model of the three Dryden filters for the step ``dt_s`` [s].

    The three filters are stacked into one 5-state system and discretised with a single matrix
    exponential (:func:`van_loan`); each filter's block is then scaled by ``S = sqrt(P)`` (its
    stationary covariance is diagonal) so that the states have unit stationary covariance.
    """
    a, b = np.zeros((5, 5)), np.zeros((5, 3))
    scale, out = np.zeros(5), np.zeros((3, 5))
    for i, (axis, sl) in enumerate(zip(AXES, BLOCKS, strict=True)):
        a_i, b_i, c_i, p_i = shaping_filter(axis, params.sigma_mps[i], params.length_m[i],
                                            airspeed_mps)
        a[sl, sl], b[sl, i] = a_i, b_i[:, 0]
        scale[sl] = np.sqrt(np.diag(p_i))
        out[i, sl] = c_i[0] * scale[sl]
    phi_d, q_d = van_loan(a, b, dt_s)
    phi, gain = np.zeros((5, 5)), np.zeros((5, 5))
    for sl in BLOCKS:  # x = S x_n: phi_n = S^-1 phi S, Q_n = S^-1 Q S^-1
        s = scale[sl]
        phi[sl, sl] = phi_d[sl, sl] * s[None, :] / s[:, None]
        gain[sl, sl] = _factor(q_d[sl, sl] / np.outer(s, s))
    for arr in (phi, gain, out):
        arr.setflags(write=False)  # shared between winds through the band cache
    return DiscreteDryden(params, float(airspeed_mps), float(dt_s), phi, gain, out)


def propagate(model: DiscreteDryden, x0: np.ndarray, z: np.ndarray) -> np.ndarray:
    """States ``x[0..n]`` of ``x[k+1] = phi x[k] + noise_gain z[k]`` from ``x0``, vectorised.

    The same recursion as stepping one draw at a time (to rounding), run with IIR filters: per
    filter block, each state is the sum over the block's inputs of a rational filter
    ``(zI - phi)^-1``, fed with ``x0`` as the first input and ``noise_gain z[k]`` after it.

    Parameters
    ----------
    model : DiscreteDryden
    x0 : numpy.ndarray
        (5,) state at step 0.
    z : numpy.ndarray
        (n, 5) standard normal draws for steps ``0 .. n-1``.

    Returns
    -------
    numpy.ndarray
        (n + 1, 5) states at steps ``0 .. n``.
    """
    from scipy.signal import lfilter, ss2tf  # here: scipy.signal costs ~1 s to import

    e = model.noise_gain @ z.T  # (5, n): one contiguous row per state
    n = e.shape[1]
    states = np.empty((5, n + 1))
    for sl in BLOCKS:
        phi = model.phi[sl, sl]
        k = phi.shape[0]
        inputs = np.concatenate([x0[sl, None], e[sl], np.zeros((k, 1))], axis=1)
        eye = np.eye(k)
        for i in range(k):
            acc = np.zeros(n + 2)
            for m in range(k):
                num, den = ss2tf(phi, eye[:, m:m + 1], eye[i:i + 1], np.zeros((1, 1)))
                acc += lfilter(num[0], den, inputs[m])
            states[sl.start + i] = acc[1:]
    return states.T
