"""The metric geometry the continuous layer senses events with."""

from __future__ import annotations

import pytest

from swarmdes.mission.compass import SUBZONES
from swarmdes.mission.grid import MapSpec
from swarmdes.sim.geometry import Geometry

GEO = Geometry(MapSpec(), 3.0, 1.0)


def test_zones_and_centres() -> None:
    assert GEO.centre(1) == (1.5, 13.5) and GEO.centre(13) == (7.5, 7.5)
    assert GEO.zone_at(1.5, 13.5) == 1 and GEO.zone_at(-0.1, 5.0) is None
    for z in MapSpec().zones:
        assert GEO.zone_at(*GEO.centre(z)) == z


def test_borders_and_crossings() -> None:
    x, y = GEO.centre(13)
    assert GEO.border_distance(13, "n", x, y) == pytest.approx(1.5)
    assert GEO.border_point(13, "e", 0.5) == (8.5, 7.5)
    assert GEO.crossed(13, x, y + 1.7, 0.1) == "n" and GEO.crossed(13, x, y + 1.55, 0.1) is None
    assert GEO.depth_inside(13, x + 1.0, y) == pytest.approx(0.5)


def test_subzones() -> None:
    for sub in SUBZONES:
        assert GEO.subzone_at(*GEO.subzone_centre(sub)) == sub
    assert GEO.subzone_centre("A") == (6.75, 8.25)


def test_nfz_direction() -> None:
    assert GEO.nfz_direction(0.2, 7.0) == (-1.0, 0.0)
    assert GEO.nfz_direction(7.0, 14.9) == (0.0, 1.0)


def test_the_tabled_sensing_agrees_with_the_border_distances() -> None:
    # crossed, depth_inside and zone_at read precomputed tables; they must answer what
    # border_distance and the map's own zone_at give, at every point, edges included.
    import random

    rng = random.Random(7)
    s = GEO.zone_size
    points = [(rng.uniform(-1.0, 16.0), rng.uniform(-1.0, 16.0)) for _ in range(2000)]
    points += [(k * s, m * s) for k in range(6) for m in range(6)]  # the grid lines
    directions = ("n", "e", "s", "w")
    for x, y in points:
        for zone in (1, 7, 13, 25):
            dists = [GEO.border_distance(zone, d, x, y) for d in directions]
            past = [d for d, b in zip(directions, dists, strict=True) if b < -0.1]
            assert GEO.crossed(zone, x, y, 0.1) == (past[0] if past else None)
            assert GEO.depth_inside(zone, x, y) == min(dists)
        inside = 0.0 <= x < GEO.width and 0.0 < y <= GEO.height
        want = GEO.map.zone_at(int((GEO.height - y) // s), int(x // s)) if inside else None
        assert GEO.zone_at(x, y) == want
