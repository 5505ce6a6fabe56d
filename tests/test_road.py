"""Road profiles (docs/MODEL.md section 4): the spectrum is ISO 8608's, seeds reproduce, and the
grid evaluation equals the direct sum."""

import numpy as np
import pytest
from scipy.signal import welch

from vbi import ParameterError, Scenario, load_case
from vbi.model.road import N0, RoadProfile, psd
from vbi.solve.solver import build_problem


def test_same_seed_same_road_other_seed_other_road():
    x = np.linspace(-5, 60, 300)
    a, b, c = (RoadProfile(64e-6, seed=s).height(x) for s in (7, 7, 8))
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - c)) > 1e-3


def test_variance_is_the_integral_of_the_psd():
    """σ² = ∫ S(n) dn = S(n0) n0² (1/n_min − 1/n_max) over the band, for a long stretch."""
    road = RoadProfile(256e-6, seed=1)
    r, _ = road.on_grid(0.0, 0.01, 300_000)  # 3 km, 1 cm spacing
    expected = 256e-6 * N0**2 * (1 / 0.01 - 1 / 10.0)
    assert np.var(r) == pytest.approx(expected, rel=0.1)


def test_spectrum_follows_iso_8608():
    road = RoadProfile(64e-6, seed=2)
    h = 0.02
    r, _ = road.on_grid(0.0, h, 2**17)  # 2.6 km
    n, P = welch(r, fs=1 / h, nperseg=2**14)  # one-sided PSD, m^3
    band = (n > 0.05) & (n < 5.0)
    ratio = P[band] / psd(n[band], 64e-6)
    assert np.median(ratio) == pytest.approx(1.0, rel=0.1)
    assert np.all((ratio > 0.2) & (ratio < 5))


def test_grid_evaluation_equals_the_direct_sum_with_slope():
    road = RoadProfile(1024e-6, seed=5)
    x0, h, m = -4.27, 0.015, 2001
    r, s = road.on_grid(x0, h, m)
    x = x0 + h * np.arange(m)
    pick = np.arange(0, m, 50)
    rd, sd = road.height_and_slope(x[pick])
    np.testing.assert_allclose(r[pick], rd, atol=1e-11 * np.abs(rd).max())
    np.testing.assert_allclose(s[pick], sd, atol=1e-10 * np.abs(sd).max())
    # the slope is the derivative of the height
    np.testing.assert_allclose(np.gradient(r, h)[5:-5:50], s[5:-5:50], rtol=0,
                               atol=0.05 * np.abs(s).max())


def test_the_transform_is_exact_to_rounding_on_long_fine_grids():
    """Bluestein's chirp with the exact integer k² (reduced to whole turns before the
    exponential) keeps the grid evaluation within ~1e-12 of the direct sum of 32 768
    harmonics; scipy.signal.CZT, which raises w to the power k²/2, was 1e-10 to 4e-10 off
    on these grids, so this bound is tighter than the transform the code used before."""
    road = RoadProfile(1024e-6, seed=5)
    for x0, h, m in ((-10.0, 0.06, 6000), (0.0, 0.001, 3000)):
        r, s = road.on_grid(x0, h, m)
        x = x0 + h * np.arange(m)
        pick = np.arange(0, m, 7)
        rd, sd = road.height_and_slope(x[pick])
        assert np.abs(r[pick] - rd).max() < 5e-12 * np.abs(rd).max()
        assert np.abs(s[pick] - sd).max() < 5e-11 * np.abs(sd).max()
    # several starts at once (one per wheel) equal one start at a time
    both = road.on_grid([1.0, -3.5], 0.02, 500)
    for row, start in zip(both[0], (1.0, -3.5), strict=True):
        np.testing.assert_allclose(row, road.on_grid(start, 0.02, 500)[0], rtol=0,
                                   atol=1e-15)


def test_points_off_a_grid_equal_the_direct_sum():
    """``at_points`` (the harmonics' exponentials from two short tables) against the
    direct sum of 32 768 cosines, on and far off the beam, for a rough and a smooth
    class, within the bounds the grid transform keeps (the slope weights the phase
    rounding of the high harmonics by 2π n_k: ~1e-11 at 400 m)."""
    rng = np.random.default_rng(4)
    x = np.concatenate([[-4.27, 0.0, 30.0], rng.uniform(-50, 400, 20)]).reshape(-1, 1)
    for Sn0, seed in ((1024e-6, 5), (16e-6, 0)):
        road = RoadProfile(Sn0, seed=seed)
        r, s = road.at_points(x)
        rd, sd = road.height_and_slope(x)
        assert r.shape == x.shape and s.shape == x.shape
        assert np.abs(r - rd).max() < 5e-12 * np.abs(rd).max()
        assert np.abs(s - sd).max() < 5e-11 * np.abs(sd).max()
    assert np.all(RoadProfile(0.0).at_points(x)[0] == 0.0)


def test_profile_repeats_far_beyond_any_wheel_path():
    assert RoadProfile(64e-6).repeat_length > 3000.0


def test_table2_uses_its_class_b_road_by_default():
    case = load_case("table2")
    assert build_problem(case, Scenario()).road.Sn0 == 64e-6
    assert build_problem(case, Scenario(road="none")).road is None
    assert build_problem(case, Scenario(road="D")).road.Sn0 == 1024e-6
    assert build_problem(case.replace(Sn0=0.0)).road is None


def test_bad_road_inputs():
    with pytest.raises(ParameterError, match="'Sn0'"):
        RoadProfile(-1e-6)
    with pytest.raises(ParameterError, match="'seed'"):
        RoadProfile(1e-6, seed=-2)
    with pytest.raises(ParameterError, match="'road'"):
        RoadProfile.from_class("Z")


def test_fast_transform_length_is_the_least_5_smooth_number_not_below_n():
    from vbi.model.road import _fast_length

    def smooth(m):
        for p in (2, 3, 5):
            while m % p == 0:
                m //= p
        return m == 1

    for n in (1, 2, 7, 97, 1000, 35768, 65537):
        got = _fast_length(n)
        assert got >= n and smooth(got)
        assert not any(smooth(m) for m in range(n, got)), n


def test_grid_cache_returns_the_same_road_never_an_alias_and_stays_bounded(monkeypatch):
    """A sweep's second model at one speed reuses the road on its grid: the same numbers
    as a fresh evaluation, a copy the caller may change, other seeds or grids not mixed
    up, and the cache never above its byte bound. (Spacings off the millimetre lattice:
    those grids are transformed and cached one by one.)"""
    from vbi.model import road as R

    monkeypatch.setattr(R, "_GRIDS", R.OrderedDict())
    a = RoadProfile(256e-6, seed=3)
    first = a.on_grid([-4.0, 0.0], 0.0205, 400)
    first[0][...] = 0.0  # the caller's copy
    again = RoadProfile(256e-6, seed=3).on_grid([-4.0, 0.0], 0.0205, 400)
    direct = a._on_grid(np.array([-4.0, 0.0]), 0.0205, 400, (2, 400))
    np.testing.assert_array_equal(again[0], direct[0])
    np.testing.assert_array_equal(again[1], direct[1])
    assert len(R._GRIDS) == 1
    other_seed = RoadProfile(256e-6, seed=4).on_grid([-4.0, 0.0], 0.0205, 400)[0]
    other_h = a.on_grid([-4.0, 0.0], 0.0215, 400)[0]
    assert not np.allclose(other_seed, again[0]) and not np.allclose(other_h, again[0])
    assert len(R._GRIDS) == 3
    monkeypatch.setattr(R, "_GRID_CACHE_BYTES", 2 * 2 * 400 * 8 * 2)  # two entries
    a.on_grid([-4.0, 0.0], 0.0225, 400)
    assert len(R._GRIDS) == 2
    with pytest.raises(ValueError):
        a.phases[0] = 1.0  # one spectrum per seed in a process, shared: read-only


def test_crossings_on_the_millimetre_lattice_share_one_exact_evaluation(monkeypatch):
    """Every integer speed at dt = 1 ms reads the road from one lattice evaluation per
    road (in fixed blocks): within rounding of the direct sum of harmonics, equal to the
    grid transformed on its own, a copy the caller may change, and the same numbers
    whatever was asked before."""
    from vbi.model import road as R

    monkeypatch.setattr(R, "_GRIDS", R.OrderedDict())
    road = RoadProfile(1024e-6, seed=5)
    starts = np.array([-4.27, 0.0])  # rear and front wheel of the half-car
    for h, m in ((0.020, 3001), (0.005, 2000), (0.085, 1200), (0.001, 500)):
        r, s = road.on_grid(starts, h, m)
        own = road._on_grid(starts, h, m, (2, m))
        x = starts[:, None] + h * np.arange(m)
        pick = np.arange(0, m, 37)
        rd, sd = road.height_and_slope(x[:, pick])
        assert np.abs(r[:, pick] - rd).max() < 5e-12 * np.abs(rd).max(), h
        assert np.abs(s[:, pick] - sd).max() < 5e-11 * np.abs(sd).max(), h
        assert np.abs(r - own[0]).max() < 5e-12 * np.abs(own[0]).max()
        r[...] = 0.0  # the caller's copy
    blocks = sorted(k[-1] for k in R._GRIDS if k[0] == "lattice")
    assert blocks == [0, 1] and len(R._GRIDS) == 2  # two blocks served all four (100 m)
    # the same grid asked first in a fresh cache: identical numbers (no history)
    again = road.on_grid(starts, 0.085, 1200)
    monkeypatch.setattr(R, "_GRIDS", R.OrderedDict())
    np.testing.assert_array_equal(road.on_grid(starts, 0.085, 1200)[0], again[0])
    assert len(R._GRIDS) == 2
    # off the lattice (a spacing or a start between millimetres, or too long a stretch):
    # transformed on its own
    road.on_grid(starts, 0.0175, 100)
    road.on_grid(starts + 0.0004, 0.02, 100)
    road.on_grid(starts, 0.1, 3000)  # 300 m
    assert len(R._GRIDS) == 5


def test_a_road_crossed_once_is_transformed_on_the_crossings_own_grid(monkeypatch):
    """``lattice=False`` (a road one run crosses): no lattice block; tyres a whole number
    of steps (or of a fraction of a step) apart read one transform of the coarsest common
    grid, others one transform each; all agree with the direct sum and with the lattice."""
    from vbi.model import road as R

    monkeypatch.setattr(R, "_GRIDS", R.OrderedDict())
    shared, once = RoadProfile(1024e-6, seed=5), RoadProfile(1024e-6, seed=5, lattice=False)
    calls = []
    monkeypatch.setattr(R.RoadProfile, "_on_grid", lambda self, *a, _f=R.RoadProfile._on_grid:
                        calls.append(a[0].size) or _f(self, *a))
    # a truck's five axles at 20 m/s, dt = 1 ms (offsets 150..640 steps) and at 21 m/s
    # (whole millimetres: one grid of 1/21 step), a half-car's two at 20 m/s with the rear
    # axle 4.27 m back (213.5 steps: one grid of half steps), and three axles on no common
    # grid (one transform each)
    for starts, h, m, rows in (([0.0, -3.0, -10.6, -11.7, -12.8], 0.020, 2066, [1]),
                               ([0.0, -3.0, -10.6, -11.7, -12.8], 0.021, 2000, [1]),
                               ([0.0, -4.27], 0.020, 3001, [1]),
                               ([0.0, -3.0004, -10.6], 0.021, 2000, [3])):
        calls.clear()
        R._GRIDS.clear()
        starts = np.array(starts)
        r, s = once.on_grid(starts, h, m)
        assert calls == rows and not [k for k in R._GRIDS if k[0] == "lattice"]
        x = starts[:, None] + h * np.arange(m)
        pick = np.arange(0, m, 41)
        rd, sd = once.height_and_slope(x[:, pick])
        assert np.abs(r[:, pick] - rd).max() < 5e-12 * np.abs(rd).max(), h
        assert np.abs(s[:, pick] - sd).max() < 5e-11 * np.abs(sd).max(), h
        rl, sl = shared.on_grid(starts, h, m)
        assert np.abs(r - rl).max() < 5e-12 * np.abs(rl).max()
        assert np.abs(s - sl).max() < 5e-11 * np.abs(sl).max()
    with pytest.raises(ParameterError, match="lattice"):
        RoadProfile(1e-6, lattice=1)


def test_interpolated_road_between_lattice_points_is_close_to_the_direct_sum():
    """For points no grid holds (a vehicle changing speed): cubic Hermite between the
    lattice's exact heights and slopes, exact on the lattice points."""
    rng = np.random.default_rng(8)
    x = rng.uniform(-8.0, 150.0, 300)
    for Sn0, seed in ((1024e-6, 5), (64e-6, 0)):
        road = RoadProfile(Sn0, seed=seed)
        r, s = road.interpolated(x)
        rd, sd = road.height_and_slope(x)
        assert np.abs(r - rd).max() < 1e-8 * np.abs(rd).max()
        assert np.abs(s - sd).max() < 5e-6 * np.abs(sd).max()
        on = np.arange(-500, 90_000, 997) * 1e-3
        np.testing.assert_allclose(road.interpolated(on)[0], road.on_grid(on[0], 0.997,
                                                                          on.size)[0],
                                   rtol=0, atol=1e-15)
    far = RoadProfile(64e-6)  # points further apart than a block: read block by block
    height, slope = far.interpolated(np.array([0.0, 500.0]))
    for k, x in enumerate((0.0, 500.0)):
        assert (height[k], slope[k]) == tuple(v[0] for v in far.interpolated(np.array([x])))
