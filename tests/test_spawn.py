import numpy as np
import pytest

from traversability import frames, terrain
from traversability.errors import InputError
from traversability.spawn import flat_spawns, make_spawns, random_spawns


def test_random_spawns_stay_inside_the_margin_and_yaw_is_independent():
    spawns = random_spawns((500, 500), 0.02, 2000, 0.44, seed=1)
    assert (spawns[["x", "y"]].abs() <= 5 - 0.44).all().all()
    assert spawns["yaw"].between(0, 2 * np.pi).all()
    # the defect of the method it extends: yaw drawn from the same number as y
    assert abs(np.corrcoef(spawns["yaw"], spawns["y"])[0, 1]) < 0.1
    assert abs(np.corrcoef(spawns["yaw"], spawns["x"])[0, 1]) < 0.1


def test_flat_spawns_never_land_on_an_obstacle():
    heights = terrain.bars((300, 300), 0.02, 3, height=0.2, feature_size=1.5, width=0.1)
    spawns = flat_spawns(heights, 0.02, 12, 0.44, seed=0, window=0.8)
    assert len(spawns) == 12
    for x, y in zip(spawns["x"], spawns["y"]):
        row, col = frames.world_to_pixel(x, y, heights.shape, 0.02)
        r, c = int(round(row)), int(round(col))
        window = heights[r - 20 : r + 21, c - 20 : c + 21]
        assert window.max() == 0, (x, y)


def test_no_room_fails_naming_the_file():
    with pytest.raises(InputError, match="maps/x.npz: .*leaves no room"):
        make_spawns("random", np.zeros((30, 30)), 0.02, 3, 0.44, 0, source="maps/x.npz")


def test_edge_spawns_face_an_edge_a_short_walk_ahead():
    heights = terrain.step((300, 300), 0.02, 0, height=0.2, distance=0.0)  # a step up at x = 0, north-south
    spawns = make_spawns("edges", heights, 0.02, 200, 0.44, seed=2)
    assert len(spawns) == 200
    assert (spawns[["x", "y"]].abs() <= 3 - 0.44 + 1e-9).all().all()
    # the edge lies 0.3 to 1.2 m ahead along the heading (its pixels reach 2 cm either side of x = 0),
    # from either side: up the step and down it
    facing = np.abs(np.cos(spawns["yaw"])) > 0.3
    ahead = -spawns["x"][facing] / np.cos(spawns["yaw"][facing])
    assert ahead.between(0.3 - 0.07, 1.2 + 0.07).all()
    assert 0.3 < (spawns["x"] > 0).mean() < 0.7
    assert spawns.equals(make_spawns("edges", heights, 0.02, 200, 0.44, seed=2))


def test_edge_spawns_on_a_map_without_edges_are_random():
    flat = np.zeros((200, 200), np.float32)
    spawns = make_spawns("edges", flat, 0.02, 20, 0.44, seed=1)
    assert spawns.equals(random_spawns((200, 200), 0.02, 20, 0.44, seed=1))
