"""The scene: obstacles and forbidden volumes, and the shapes they are made of."""

import numpy as np
import pytest

from reachrl import Box, Capsule, Cylinder, Scene, Sphere


def test_forbidden_volumes_contain_points_and_scenes_grow():
    zone = Box(center=[0.1, 0.0, 0.0], size=[0.02, 0.04, 0.06], name="zone")
    scene = Scene(forbidden=[zone])
    assert scene.in_forbidden([0.1, 0.019, -0.029]) and not scene.in_forbidden([0.1, 0.021, 0.0])
    more = scene.with_obstacles(Sphere([0.0, 0.0, 0.5], 0.1))
    assert len(more.obstacles) == 1 and more.forbidden == scene.forbidden and len(scene.obstacles) == 0


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: Box(center=[np.nan, 0, 0], size=[0.1, 0.1, 0.1], name="b"), "b: center must be 3 finite numbers"),
        (lambda: Box(center=[0, 0, 0], size=[0.1, -0.1, 0.1], name="b"), "b: size must be positive"),
        (lambda: Box(center=[0, 0, 0], size=[0.1, 0.1], name="b"), "b: size must be 3 finite numbers"),
        (lambda: Box(center=[0, 0, 0], size=[0.1, 0.1, 0.1], rpy=[0, np.inf, 0], name="b"), "b: rpy"),
        (lambda: Sphere([0, 0, 0], -1.0, name="s"), "s: radius must be positive"),
        (lambda: Sphere([0, 0, 0], 0.0, name="s"), "s: radius must be positive"),
        (lambda: Sphere([0, 0, 0], "big", name="s"), "s: radius must be a number"),
        (lambda: Cylinder([0, 0, 0], 0.1, -1.0, name="c"), "c: length must be positive"),
        (lambda: Cylinder([0, 0, 0], np.nan, 1.0, name="c"), "c: radius"),
        (lambda: Capsule([0, 0, 0], 0.1, -0.1, name="k"), "k: length must be 0 or at least"),
        (lambda: Scene(["not a shape"]), "Scene obstacles must be"),
    ],
)
def test_bad_shapes_are_refused_where_they_are_made(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_shapes_keep_their_fields_as_tuples_of_floats():
    b = Box(center=np.array([1, 2, 3]), size=[1, 1, 1])
    assert b.center == (1.0, 2.0, 3.0) and all(isinstance(x, float) for x in b.size)
    assert Capsule([0, 0, 0], 0.1, 0.0).length == 0.0


def test_the_drawings_rotation_is_the_cores():
    """``rotation`` (the figures' and the view's) places a box's corners where
    the core's collision test finds the box."""
    from reachrl.world.scene import rotation

    np.testing.assert_allclose(rotation([0.0, 0.0, np.pi / 2]) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
    box = Box(center=(0.1, -0.2, 0.3), size=(0.4, 0.1, 0.02), rpy=(0.3, -0.7, 1.1), name="slab")
    scene = Scene(forbidden=[box])
    R = rotation(box.rpy)
    for corner in np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)]) * box.half_extents:
        assert scene.in_forbidden(R @ (0.98 * corner) + box.center)
        assert not scene.in_forbidden(R @ (1.05 * corner) + box.center)


def test_forbidden_distances_are_the_analytic_distances_to_the_volumes():
    from reachrl import Box, Scene, Sphere

    scene = Scene([], [Sphere([0.5, 0.0, 0.2], 0.1, name="ball"), Box([0.0, 0.5, 0.0], [0.2, 0.2, 0.2], name="crate")])
    points = np.array([[0.5, 0.0, 0.5], [0.5, 0.0, 0.25], [0.0, 0.9, 0.0], [0.3, 0.7, 0.2]])
    d = scene.forbidden_distances(points)
    np.testing.assert_allclose(
        d[:, 0], [0.2, 0.0, np.linalg.norm([-0.5, 0.9, -0.2]) - 0.1, np.linalg.norm([-0.2, 0.7, 0.0]) - 0.1], atol=1e-9
    )
    # the box spans [-0.1, 0.1] x [0.4, 0.6] x [-0.1, 0.1]
    np.testing.assert_allclose(
        d[:, 1],
        [np.linalg.norm([0.4, 0.4, 0.4]), np.linalg.norm([0.4, 0.4, 0.15]), 0.3, np.linalg.norm([0.2, 0.1, 0.1])],
        atol=1e-9,
    )
    with pytest.raises(ValueError, match=r"points must be a finite \(M, 3\) array"):
        scene.forbidden_distances([[np.nan, 0.0, 0.0]])
