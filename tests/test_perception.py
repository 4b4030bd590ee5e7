"""Tests of frog_env.perception: perfect and camera models, boundary noise, map encoding."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frog_env import intervals as iv
from frog_env.perception import ForbiddenMap, Perception, PerceptionConfig
from frog_env.terrain import Layout, Obstacle, TerrainConfig, generate_layout, track_intervals

SETTINGS = settings(max_examples=30, deadline=None)
CAMERA = PerceptionConfig(model="camera")
DENSE = TerrainConfig(density=2.0)
seeds = st.integers(0, 2**32 - 1)


def lay(*obstacles: Obstacle) -> Layout:
    return Layout(8.0, "mark", obstacles)


def walk(p: Perception, x_end: float, step: float = 0.05) -> ForbiddenMap:
    """Update ``p`` from trunk x = 0 to ``x_end`` (m) in ``step`` increments."""
    for x in np.arange(0.0, x_end + 1e-9, step):
        p.update(float(x))
    return p.map


# --------------------------------------------------------------------------- perfect + noise


@SETTINGS
@given(seeds)
def test_perfect_map_equals_track_intervals(seed: int) -> None:
    layout = generate_layout(DENSE, seed)
    p = Perception(layout, PerceptionConfig(), np.random.default_rng(seed))
    expected = ForbiddenMap(track_intervals(layout))
    assert p.map == expected
    assert p.update(3.0, 0.0, 0.0) == expected
    fixed = Perception(layout, PerceptionConfig(follow_robot=False), np.random.default_rng(seed))
    assert fixed.update(3.0, 0.1, 0.2) == expected
    for got, want in zip(fixed.map.tracks, track_intervals(layout), strict=True):
        np.testing.assert_array_equal(got, want)


@SETTINGS
@given(seeds, st.floats(-0.3, 0.3), st.floats(-0.3, 0.3))
def test_perfect_map_tracks_follow_the_trunk(seed: int, dy: float, yaw: float) -> None:
    layout = generate_layout(DENSE, seed)
    p = Perception(layout, PerceptionConfig(), np.random.default_rng(seed))
    widened = 0.05 + 0.45 * abs(np.sin(yaw))
    expected = ForbiddenMap(track_intervals(layout, (0.3 + dy, -0.3 + dy), widened))
    assert p.update(2.0, dy, yaw) == expected


@SETTINGS
@given(seeds, st.floats(-0.3, 0.3), st.floats(-0.3, 0.3))
def test_tracks_follow_the_ground_point_not_the_swaying_trunk(
    seed: int, dy: float, sway: float
) -> None:
    layout = generate_layout(DENSE, seed)
    p = Perception(layout, PerceptionConfig(), np.random.default_rng(seed))
    expected = ForbiddenMap(track_intervals(layout, (0.3 + dy, -0.3 + dy)))
    assert p.update(2.0, dy + sway, 0.0, ground_y=dy) == expected


@SETTINGS
@given(seeds)
def test_noise_is_deterministic_per_seed(seed: int) -> None:
    layout = generate_layout(DENSE, seed)
    noisy = PerceptionConfig(boundary_noise=0.03)
    a = Perception(layout, noisy, np.random.default_rng(seed))
    b = Perception(layout, noisy, np.random.default_rng(seed))
    assert a.map == b.map
    assert a.obstacles == b.obstacles
    for ob in a.obstacles:
        assert ob.x_min < ob.x_max and ob.y_min < ob.y_max
    if layout.obstacles:
        c = Perception(layout, noisy, np.random.default_rng(seed + 1))
        assert c.obstacles != a.obstacles


@SETTINGS
@given(seeds)
def test_zero_noise_is_perfect_and_draws_nothing(seed: int) -> None:
    layout = generate_layout(DENSE, seed)
    gen = np.random.default_rng(seed)
    state = gen.bit_generator.state
    p = Perception(layout, PerceptionConfig(boundary_noise=0.0), gen)
    assert gen.bit_generator.state == state
    assert p.obstacles == layout.obstacles
    assert p.map == ForbiddenMap(track_intervals(layout))


def test_noise_is_fixed_per_episode_and_redrawn_on_reset() -> None:
    layout = generate_layout(DENSE, 3)
    p = Perception(layout, PerceptionConfig(boundary_noise=0.05), np.random.default_rng(0))
    first = p.map
    assert p.update(1.0) == first and p.update(4.0) == first
    assert p.map != ForbiddenMap(track_intervals(layout))
    assert p.reset() != first
    other = generate_layout(DENSE, 4)
    p.reset(other)
    assert len(p.obstacles) == len(other.obstacles)


def test_huge_noise_keeps_obstacles_valid() -> None:
    layout = lay(Obstacle(2.0, 2.01, 0.2, 0.21))
    p = Perception(layout, PerceptionConfig(boundary_noise=1.0), np.random.default_rng(1))
    (ob,) = p.obstacles
    assert ob.x_min < ob.x_max and ob.y_min < ob.y_max


# --------------------------------------------------------------------------- camera


def test_footprint_geometry() -> None:
    d_near, d_far = CAMERA.footprint
    assert d_near == pytest.approx(0.93 / math.tan(math.radians(40.0 + 29.7)))
    assert d_far == 3.0  # h / tan(10.3 deg) = 5.1 m, capped by max_range
    level = PerceptionConfig(camera_pitch_deg=20.0, max_range=7.0).footprint
    assert level[1] == 7.0  # upper edge above the horizon
    steep = PerceptionConfig(camera_pitch_deg=80.0, fov_deg=40.0).footprint
    assert steep[0] == 0.0 and steep[1] == pytest.approx(0.93 / math.tan(math.radians(60.0)))


def test_camera_sees_nothing_behind_or_beyond_range() -> None:
    behind = Obstacle(-3.0, -2.0, -0.8, 0.8)
    far = Obstacle(4.2, 4.5, -0.8, 0.8)  # camera reach at trunk x = 0: 0.5 + 3.0 = 3.5 m
    p = Perception(lay(behind, far), CAMERA, np.random.default_rng(0))
    assert p.map == ForbiddenMap.empty()
    assert p.update(0.0) == ForbiddenMap.empty()
    m = p.update(1.0)  # reach 4.5: the far obstacle's near part enters the footprint
    np.testing.assert_allclose(m.tracks[0], [[4.2, 4.5]])
    partial = Perception(lay(far), CAMERA, np.random.default_rng(0)).update(0.9)
    np.testing.assert_allclose(partial.tracks[1], [[4.2, 4.4]])


def test_camera_memory_persists() -> None:
    ob = Obstacle(3.0, 3.2, -0.5, 0.5)
    p = Perception(lay(ob), CAMERA, np.random.default_rng(0))
    seen = p.update(1.0)
    np.testing.assert_array_equal(seen.tracks[0], [[3.0, 3.2]])
    assert p.update(6.0) == seen  # now behind the camera, still in the map
    assert p.update(-1.0) == seen
    p.reset()
    assert p.map == ForbiddenMap.empty()


def test_camera_blind_area_is_flat() -> None:
    # Between the feet and the footprint's near edge (x_cam + d_near = 0.84 m at trunk x = 0).
    near = Obstacle(0.7, 0.8, -0.5, -0.2)
    p = Perception(lay(near), CAMERA, np.random.default_rng(0))
    m = p.update(0.0)
    assert m == ForbiddenMap.empty()
    assert m.sample(1, [0.75]).tolist() == [0.0]
    perfect = Perception(lay(near)).map
    assert perfect.sample(1, [0.75]).tolist() == [1.0]


def test_camera_lateral_footprint_follows_trunk_y() -> None:
    # Left band y in (0.25, 0.35) is 0.25 m off-centre: visible from x_cam + 0.25 / tan(29.7).
    ob = Obstacle(0.9, 0.92, 0.2, 0.5)
    centred = Perception(lay(ob), CAMERA, np.random.default_rng(0)).update(0.0)
    assert centred == ForbiddenMap.empty()
    fixed_tracks = dataclasses.replace(CAMERA, follow_robot=False)
    shifted = Perception(lay(ob), fixed_tracks, np.random.default_rng(0)).update(0.0, trunk_y=0.3)
    np.testing.assert_allclose(shifted.tracks[0], [[0.9, 0.92]])


@settings(max_examples=10, deadline=None)
@given(seeds)
def test_camera_walk_reveals_the_perfect_map(seed: int) -> None:
    layout = generate_layout(DENSE, seed)
    for noise in (0.0, 0.02):
        gen_a, gen_b = np.random.default_rng(seed), np.random.default_rng(seed)
        perfect = Perception(layout, PerceptionConfig(boundary_noise=noise), gen_a).map
        camera = Perception(layout, PerceptionConfig("camera", boundary_noise=noise), gen_b)
        previous = ForbiddenMap.empty()
        xs = np.linspace(-1.0, 10.0, 1101)
        for x in np.arange(0.0, layout.goal_x + 1.0, 0.1):
            m = camera.update(float(x))
            for track in (0, 1):  # memory only grows, and never exceeds the truth
                assert np.all(m.sample(track, xs) >= previous.sample(track, xs))
                assert np.all(m.sample(track, xs) <= perfect.sample(track, xs))
            previous = m
        for got, want in zip(camera.map.tracks, perfect.tracks, strict=True):
            np.testing.assert_allclose(got, want)


# --------------------------------------------------------------------------- map + config


def test_forbidden_map_window_and_sample() -> None:
    fmap = ForbiddenMap(([[1.5, 1.2 + 0.5], [1.0, 1.2]], np.zeros((0, 2))))
    np.testing.assert_array_equal(fmap.tracks[0], [[1.0, 1.2], [1.5, 1.7]])
    assert not fmap.tracks[0].flags.writeable
    win = fmap.window(1.0, length=1.0, n=11)
    assert win.shape == (2, 11) and win.dtype == np.float32
    xs = np.linspace(1.0, 2.0, 11)
    np.testing.assert_array_equal(win[0], iv.sample(fmap.tracks[0], xs))
    assert win[1].sum() == 0.0
    assert fmap.window(0.0).shape == (2, 30)
    with pytest.raises(ValueError, match="track"):
        fmap.sample(2, [0.0])
    with pytest.raises(ValueError, match="n="):
        fmap.window(0.0, n=0)


BAD = {
    "model": dict(model="lidar"),
    "boundary_noise": dict(boundary_noise=-0.01),
    "half_width": dict(half_width=math.nan),
    "camera_x": dict(camera_x=math.inf),
    "camera_height": dict(camera_height=0.0),
    "camera_pitch_deg": dict(camera_pitch_deg=95.0),
    "fov_deg": dict(fov_deg=180.0),
    "max_range": dict(max_range=-1.0),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_config_names_field(name: str) -> None:
    value = next(iter(BAD[name].values()))
    with pytest.raises(ValueError, match=name) as info:
        PerceptionConfig(**BAD[name])
    assert str(value) in str(info.value)


def test_bool_is_not_a_number() -> None:
    with pytest.raises(ValueError, match="max_range=True"):
        PerceptionConfig(max_range=True)


def test_update_rejects_nan() -> None:
    p = Perception(lay(), CAMERA, np.random.default_rng(0))
    with pytest.raises(ValueError, match="trunk_x"):
        p.update(math.nan)
    with pytest.raises(ValueError, match="ground_y"):
        p.update(1.0, 0.0, 0.0, ground_y=math.inf)
