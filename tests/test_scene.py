"""The scene: obstacles and forbidden volumes, and the shapes they are made of."""

import pytest

from reachrl import Box, Scene, Sphere


def test_forbidden_volumes_contain_points_and_scenes_grow():
    zone = Box(center=[0.1, 0.0, 0.0], size=[0.02, 0.04, 0.06], name="zone")
    scene = Scene(forbidden=[zone])
    assert scene.in_forbidden([0.1, 0.019, -0.029]) and not scene.in_forbidden([0.1, 0.021, 0.0])
    more = scene.with_obstacles(Sphere([0.0, 0.0, 0.5], 0.1))
    assert len(more.obstacles) == 1 and more.forbidden == scene.forbidden and len(scene.obstacles) == 0


def test_bad_shapes_are_refused_in_the_scene():
    with pytest.raises(ValueError, match="size"):
        Scene([Box(center=[0, 0, 0], size=[0.1, -0.1, 0.1])])
    with pytest.raises(ValueError, match="radius"):
        Scene([Sphere([0, 0, 0], 0.0)])
