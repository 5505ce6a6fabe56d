"""Random road profiles of docs/MODEL.md section 4 (paper eqs. 32-35, Table 1, ISO 8608).

``r(x) = Σ_k a_k cos(2π n_k x + θ_k)`` with ``a_k = sqrt(2 S(n_k) Δn)``, ``S(n) = S(n0)
(n/n0)^-2``, ``n0 = 0.1`` cycle/m, ``n_k`` the midpoints of ``N`` equal bands of ``[n_min,
n_max] = [0.01, 10]`` cycle/m, and phases ``θ_k`` uniform on ``[0, 2π)`` drawn from NumPy's
PCG64 generator with the given seed (the same road on every machine); a ``lane`` k > 0 is
the seed's k-th spawned stream, an independent road. On a uniform grid the sum is evaluated
exactly by a chirp z-transform: read from the road's one evaluation on its millimetre
lattice (shared by every integer speed at dt = 1 ms), or, for a road one run crosses
(``lattice=False``), on that run's own grid. Heights in m, positive up; ``x`` along the
road in m (the beam starts at 0).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from vbi.common import one_blas_thread, read_only
from vbi.errors import ParameterError
from vbi.model.cases import roughness_classes
from vbi.model.params import check_limits, check_rule, to_number

N0 = 0.1  #: reference spatial frequency, cycle/m
N_MIN, N_MAX = 0.01, 10.0  #: band of the sum, cycle/m
#: Default number of harmonics: the profile recurs (up to one common phase shift) only
#: after 1/Δn = 3.3 km, far longer than any wheel path here.
N_HARMONICS = 32_768
#: supported S(n0), m^3 (as the case parameter ``Sn0``; Table 1's roughest class has 0.004)
SN0_LIMITS = (0.0, 1.0)


def psd(n, Sn0: float):
    """Displacement PSD ``S(n) = S(n0) (n/n0)^-2`` in m^3 (one-sided, per cycle/m)."""
    return Sn0 * (np.asarray(n, dtype=float) / N0) ** -2.0


@lru_cache(maxsize=32)
def _spectrum(Sn0: float, seed: int, n_harmonics: int, lane: int = 0):
    """Frequencies (cycle/m), amplitudes (m) and phases (rad) of a road, read-only; one
    draw of the seeded generator per road in a process."""
    dn = (N_MAX - N_MIN) / n_harmonics
    n = N_MIN + (np.arange(1, n_harmonics + 1) - 0.5) * dn
    source = seed if lane == 0 else np.random.SeedSequence(seed, spawn_key=(lane,))
    rng = np.random.Generator(np.random.PCG64(source))
    phases = rng.uniform(0.0, 2.0 * np.pi, size=n_harmonics)
    return read_only(n, np.sqrt(2.0 * psd(n, Sn0) * dn), phases)


@lru_cache(maxsize=32)
def _weights(Sn0: float, seed: int, n_harmonics: int, lane: int = 0):
    """``c_k = a_k e^{iθ_k}`` and ``2πi n_k c_k``: ``r + i(...) = Σ c_k e^{2πi n_k x}`` and
    the slope is the real part of the second sum; read-only, one per road."""
    n, a, theta = _spectrum(Sn0, seed, n_harmonics, lane)
    c = a * np.exp(1j * theta)
    return read_only(c, c * (2j * np.pi * n))


#: bytes of grid evaluations kept, least recently used first out
_GRID_CACHE_BYTES = 64 * 2**20
_GRIDS: OrderedDict = OrderedDict()
#: spacing of a road's shared lattice, m: a grid ``x0 + m h`` with ``h`` and ``x0`` on whole
#: millimetres is read from the road's one evaluation on the lattice
LATTICE_STEP = 1e-3
#: the longest stretch of road kept on the lattice, m: longer grids are transformed alone
LATTICE_MAX_SPAN = 200.0
#: the lattice is evaluated in blocks of this many points (98.3 m), block 0 from
#: x = -_LATTICE_OFFSET mm: a table2 crossing fits in one
_LATTICE_BLOCK = 3 * 2**15
_LATTICE_OFFSET = 2**13


@dataclass(frozen=True, eq=False)
class RoadProfile:
    """A seeded random road of roughness ``Sn0`` (m^3)."""

    Sn0: float  #: S(n0) in m^3 (>= 0; 0 is a smooth road); Table 1 gives the classes
    seed: int = 0  #: seed of the random phases (>= 0)
    n_harmonics: int = N_HARMONICS  #: number of cosines N
    #: 0 (the seed's own road) or k in [1, 2^32): the k-th other lane, an independent road
    lane: int = 0
    #: True: read crossings on the millimetre lattice from the road's one evaluation there,
    #: shared by every speed (a road crossed several times); False: transform each
    #: crossing's own grid (a road crossed once). The two agree to rounding.
    lattice: bool = True
    frequencies: np.ndarray = field(init=False, repr=False)
    amplitudes: np.ndarray = field(init=False, repr=False)
    phases: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        Sn0 = to_number("Sn0", self.Sn0)
        check_rule("Sn0", Sn0, "nonnegative")
        check_limits("Sn0", Sn0, SN0_LIMITS, "m^3")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer) \
                or self.seed < 0:
            raise ParameterError("seed", self.seed, "an integer >= 0")
        if not isinstance(self.n_harmonics, int | np.integer) or self.n_harmonics < 1:
            raise ParameterError("n_harmonics", self.n_harmonics, "an integer >= 1")
        if isinstance(self.lane, bool) or not isinstance(self.lane, int | np.integer) \
                or not 0 <= self.lane < 2**32:
            raise ParameterError("lane", self.lane, "an integer in [0, 2^32)")
        if not isinstance(self.lattice, bool):
            raise ParameterError("lattice", self.lattice, "True or False")
        n, amplitudes, phases = _spectrum(Sn0, int(self.seed), int(self.n_harmonics),
                                          int(self.lane))
        for name, value in (("Sn0", Sn0), ("frequencies", n), ("amplitudes", amplitudes),
                            ("phases", phases)):
            object.__setattr__(self, name, value)

    @classmethod
    def from_class(cls, road_class: str, seed: int = 0, **kw) -> RoadProfile:
        """A road of ISO class ``"A"`` .. ``"E"`` (Table 1)."""
        classes = roughness_classes()
        if road_class not in classes:
            raise ParameterError("road", road_class, f"one of {', '.join(classes)}")
        return cls(classes[road_class], seed, **kw)

    @property
    def repeat_length(self) -> float:
        """``1/Δn``, m: shifted by this length every cosine gains the same phase (the
        profile recurs up to that shift; no wheel path here comes close to it)."""
        return self.n_harmonics / (N_MAX - N_MIN)

    def height_and_slope(self, x, chunk: int = 512) -> tuple[np.ndarray, np.ndarray]:
        """``r(x)`` (m) and ``dr/dx`` at the points ``x`` (m), each of the shape of ``x``."""
        x = np.asarray(x, dtype=float)
        flat = x.ravel()
        r = np.zeros_like(flat)
        s = np.zeros_like(flat)
        if self.Sn0 == 0.0:
            return r.reshape(x.shape), s.reshape(x.shape)
        k = 2.0 * np.pi * self.frequencies
        for start in range(0, flat.size, chunk):
            arg = np.outer(flat[start:start + chunk], k) + self.phases
            r[start:start + chunk] = np.cos(arg) @ self.amplitudes
            s[start:start + chunk] = -np.sin(arg) @ (self.amplitudes * k)
        return r.reshape(x.shape), s.reshape(x.shape)

    def at_points(self, x) -> tuple[np.ndarray, np.ndarray]:
        """``r(x)`` (m) and ``dr/dx`` at a few points ``x`` (m, any shape): the sum of
        :meth:`height_and_slope` with each harmonic's ``e^{2πi n_k x}`` factored as
        ``e^{2πi n_1 x} e^{2πi j Δn x} e^{2πi m B Δn x}`` (``k = mB + j``, B = 256), within
        rounding of the direct sum. For the odd point off a grid (the end of a run)."""
        x = np.asarray(x, dtype=float)
        flat = x.ravel()
        if self.Sn0 == 0.0 or flat.size == 0:
            return np.zeros(x.shape), np.zeros(x.shape)
        n = self.frequencies
        dn = n[1] - n[0] if n.size > 1 else 0.0
        c, cs = _weights(self.Sn0, self.seed, self.n_harmonics, self.lane)
        B = 256
        u = flat * dn
        j = np.arange(B)
        m = np.arange(-(-n.size // B))
        low = np.exp(2j * np.pi * np.mod(np.outer(u, j), 1.0))
        high = np.exp(2j * np.pi * np.mod(np.outer(u * B, m), 1.0))  # u B: exact
        z = (high[:, :, None] * low[:, None, :]).reshape(flat.size, -1)[:, :n.size]
        z *= np.exp(2j * np.pi * np.mod(flat * n[0], 1.0))[:, None]
        with one_blas_thread():  # a few dot products (each one thread's on any count)
            return (z @ c).real.reshape(x.shape), (z @ cs).real.reshape(x.shape)

    def interpolated(self, x) -> tuple[np.ndarray, np.ndarray]:
        """``r`` and ``dr/dx`` at any points ``x`` (m), by cubic Hermite interpolation between
        the millimetre lattice's exact heights and slopes: for points that no grid holds (a
        vehicle changing speed); relative error ~1e-8 in height and ~1e-6 in slope. Points
        spread over more than LATTICE_MAX_SPAN are read a lattice block at a time."""
        x = np.asarray(x, dtype=float)
        if self.Sn0 == 0.0 or x.size == 0:
            return np.zeros(x.shape), np.zeros(x.shape)
        u = (x / LATTICE_STEP).ravel()
        i = np.floor(u)
        block = (i - i.min()) // (round(LATTICE_MAX_SPAN / LATTICE_STEP) - 2)
        height, slope = np.empty(u.shape), np.empty(u.shape)
        for b in np.unique(block):
            at = block == b
            height[at], slope[at] = self._hermite(u[at], i[at])
        return height.reshape(x.shape), slope.reshape(x.shape)

    def _hermite(self, u: np.ndarray, i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Heights and slopes at lattice coordinates ``u`` (``i = floor(u)``, within one
        lattice block)."""
        lo, hi = int(i.min()), int(i.max()) + 2
        r, s = self._lattice(lo, hi)
        k = (i - lo).astype(np.int64)
        u = u - i
        h = LATTICE_STEP
        h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
        h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
        height = h00 * r[k] + h10 * h * s[k] + h01 * r[k + 1] + h11 * h * s[k + 1]
        slope = ((6 * u**2 - 6 * u) / h * (r[k] - r[k + 1]) + (3 * u**2 - 4 * u + 1) * s[k]
                 + (3 * u**2 - 2 * u) * s[k + 1])
        return height, slope

    def on_grid(self, x0, h: float, count: int) -> tuple[np.ndarray, np.ndarray]:
        """``r`` and ``dr/dx`` at ``x_m = x0 + m h``, ``m = 0..count-1`` (m, m/m); for a
        sequence of starts ``x0`` (one per wheel) of shape ``(len(x0), count)``. The sum is
        a chirp z-transform in ``k``: ``Σ_k c_k w^{km}``, ``w = e^{2πiΔn h}``."""
        starts = np.atleast_1d(np.asarray(x0, dtype=float))
        shape = (count,) if np.ndim(x0) == 0 else (starts.size, count)
        if self.Sn0 == 0.0 or count == 0:
            return np.zeros(shape), np.zeros(shape)
        lattice = self._lattice_indices(starts, float(h), int(count)) if self.lattice else None
        if lattice is not None:
            lo, stride, first = lattice
            r, s = self._lattice(lo, int(first.max()) + stride * (count - 1) + 1)
            index = (first - lo)[:, None] + stride * np.arange(count)
            return r[index].reshape(shape), s[index].reshape(shape)
        key = (self.Sn0, self.seed, self.n_harmonics, self.lane, self.lattice,
               tuple(starts.tolist()), float(h), int(count), shape)
        evaluate = self._on_grid if self.lattice else self._own_grid
        r, s = _cached(key, lambda: evaluate(starts, float(h), int(count), shape))
        return r.copy(), s.copy()

    @staticmethod
    def _lattice_indices(starts, h, count):
        """``(lowest index, stride, first index of each start)`` on the millimetre lattice,
        or ``None`` when the grid is not on it or spans more than LATTICE_MAX_SPAN."""
        stride = round(h / LATTICE_STEP)
        first = np.rint(starts / LATTICE_STEP)
        if stride < 1 or abs(h - stride * LATTICE_STEP) > 1e-9 * h \
                or np.any(np.abs(starts - first * LATTICE_STEP) > 1e-9 * LATTICE_STEP
                          + 1e-12 * np.abs(starts)):
            return None
        first = first.astype(np.int64)
        span = (first.max() - first.min() + stride * (count - 1)) * LATTICE_STEP
        if span > LATTICE_MAX_SPAN:
            return None
        return int(first.min()), int(stride), first

    def _lattice(self, lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
        """Height and slope at the lattice points ``i = lo .. hi - 1`` (``x = i
        LATTICE_STEP``), read-only, from fixed cached blocks: a point's value never depends
        on which crossings came first."""
        first = (lo + _LATTICE_OFFSET) // _LATTICE_BLOCK
        last = (hi - 1 + _LATTICE_OFFSET) // _LATTICE_BLOCK
        parts = [self._lattice_block(int(b)) for b in range(first, last + 1)]
        start = first * _LATTICE_BLOCK - _LATTICE_OFFSET
        r = parts[0][0] if len(parts) == 1 else np.concatenate([p[0] for p in parts])
        s = parts[0][1] if len(parts) == 1 else np.concatenate([p[1] for p in parts])
        return r[lo - start:hi - start], s[lo - start:hi - start]

    def _lattice_block(self, b: int) -> tuple[np.ndarray, np.ndarray]:
        def evaluate():
            start = (b * _LATTICE_BLOCK - _LATTICE_OFFSET) * LATTICE_STEP
            r, s = self._on_grid(np.array([start]), LATTICE_STEP, _LATTICE_BLOCK,
                                 (_LATTICE_BLOCK,))
            return read_only(r, s)

        return _cached(("lattice", self.Sn0, self.seed, self.n_harmonics, self.lane, b),
                       evaluate)

    def _own_grid(self, starts, h, count, shape):
        """The grids of several ``starts`` from one transform of the coarsest grid
        ``min(starts) + j h/q`` (q <= 64) holding them all, when that is less work than a
        transform per start."""
        size = self.frequencies.size
        offsets = (starts - starts.min()) / h
        for q in range(1, 65) if starts.size > 1 else ():
            steps = np.rint(offsets * q)
            if np.all(np.abs(offsets * q - steps) < 1e-9 * q):
                n = int(steps.max()) + q * (count - 1) + 1
                if _fast_length(size + n) >= starts.size * _fast_length(size + count):
                    break
                r, s = self._on_grid(np.array([starts.min()]), h / q, n, (n,))
                index = steps.astype(np.int64)[:, None] + q * np.arange(count)
                return r[index].reshape(shape), s[index].reshape(shape)
        return self._on_grid(starts, h, count, shape)

    def _on_grid(self, starts, h, count, shape):
        n, a = self.frequencies, self.amplitudes
        dn = n[1] - n[0] if n.size > 1 else 1.0
        m = np.arange(count)
        carrier = np.exp(2j * np.pi * n[0] * h * m)
        c = a * np.exp(1j * (2.0 * np.pi * np.outer(starts, n) + self.phases))
        z = _czt(np.concatenate([c, c * (2j * np.pi * n)]), count, dn * h) * carrier
        r, s = z[:starts.size].real, z[starts.size:].real
        return r.reshape(shape), s.reshape(shape)

    def height(self, x) -> np.ndarray:
        """``r(x)`` in m."""
        return self.height_and_slope(x)[0]


def _cached(key, evaluate):
    """``_GRIDS[key]``, evaluated if absent; then the least recently used evaluations beyond
    _GRID_CACHE_BYTES are dropped (the newest one always stays)."""
    if key in _GRIDS:
        _GRIDS.move_to_end(key)
        return _GRIDS[key]
    _GRIDS[key] = evaluate()
    while len(_GRIDS) > 1 and sum(r.nbytes + s.nbytes for r, s in
                                  _GRIDS.values()) > _GRID_CACHE_BYTES:
        _GRIDS.popitem(last=False)
    return _GRIDS[key]


def _fast_length(n: int) -> int:
    """The least 2^a 3^b 5^c >= n (NumPy's FFT is fastest on such lengths)."""
    best = 1 << (n - 1).bit_length()
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            p = p35
            while p < n:
                p *= 2
            best = min(best, p)
            p35 *= 3
        p5 *= 5
    return best


def _czt(c: np.ndarray, count: int, turns: float) -> np.ndarray:
    """``X[..., m] = Σ_k c[..., k] w^{k m}``, ``w = e^{2πi·turns}``, ``m = 0..count-1``, by
    Bluestein's algorithm (``k m = (k² + m² − (m − k)²)/2``: a convolution, done with
    NumPy's FFT; as scipy.signal.CZT, without the cost of importing scipy.signal)."""
    size = c.shape[-1]
    length, chirp, kernel = _czt_plan(size, count, float(turns))
    spectrum = np.fft.fft(c * chirp[:size], n=length, axis=-1) * kernel
    return np.fft.ifft(spectrum, axis=-1)[..., :count] * chirp[:count]


@lru_cache(maxsize=4)
def _czt_plan(size: int, count: int, turns: float):
    """The parts of :func:`_czt` that do not depend on the coefficients (the chirp and the
    transformed kernel), read-only: every lattice block of every road shares one."""
    length = _fast_length(size + count - 1)
    k = np.arange(max(size, count), dtype=np.int64)
    # w^(k²/2) with the exact integer k², reduced to whole turns before the exponential
    chirp = np.exp(1j * np.pi * np.mod(turns * (k * k).astype(float), 2.0))
    kernel = np.zeros(length, dtype=complex)
    kernel[:count] = np.conj(chirp[:count])
    kernel[length - size + 1:] = np.conj(chirp[1:size])[::-1]
    return (length, *read_only(chirp, np.fft.fft(kernel)))


def road_label(road: RoadProfile | None, seed: int, explicit: bool = False) -> tuple[str, float,
                                                                                    int]:
    """``(road, Sn0, seed)`` of a run, for its summary: the class letter of Table 1 when
    ``Sn0`` is a class's value, ``"none"`` for a smooth road, ``"custom"`` for any other
    S(n0) or a road given explicitly (``explicit``)."""
    if road is None or road.Sn0 == 0.0:
        return "none", 0.0, seed
    if explicit:
        return "custom", road.Sn0, road.seed
    letter = next((k for k, v in roughness_classes().items() if v == road.Sn0), "custom")
    return letter, road.Sn0, road.seed
