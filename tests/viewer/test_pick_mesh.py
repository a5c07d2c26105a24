"""Picking a mesh under the pointer: the nearest triangle that covers the pixel, edge-on triangles ignored."""

from __future__ import annotations

import warnings

import numpy as np

from usdretime.viewer.camera import named_camera
from usdretime.viewer.geometry import MeshData, pick_mesh

SIZE = (400, 400)


def _mesh(path: str, tris: list[list[tuple[float, float, float]]]) -> MeshData:
    pos = np.array([p for t in tris for p in t], dtype=np.float32)
    return MeshData(path, pos, np.tile(np.float32([0, 0, 1]), (len(pos), 1)), (0.5, 0.5, 0.5))


def test_a_mesh_with_edge_on_triangles_is_picked_where_it_covers_the_pixel_without_numpy_warnings() -> None:
    """Triangles seen edge-on (zero area on screen) cover nothing and make no NaN warnings; the face-on one is hit."""
    cam = named_camera("front")
    mvp = cam.world_to_clip(1.0)
    face_on = [(-0.5, -0.5, 0.0), (0.5, -0.5, 0.0), (0.0, 0.5, 0.0)]
    edge_on = [(-0.5, 0.0, -0.5), (0.5, 0.0, -0.5), (0.0, 0.0, 0.5)]  # in a plane the front view looks along
    degenerate = [(0.1, 0.1, 0.0), (0.1, 0.1, 0.0), (0.1, 0.1, 0.0)]  # one point three times
    # three points on a slanted line: on screen its area rounds to exactly 0 while the barycentric numerators
    # do not, so u and v are infinities of opposite sign
    collinear = [(0.09918737411499023, -0.944881796836853, 0.507026195526123),
                 (0.12741342186927795, -1.0708802938461304, 0.7204634547233582),
                 (0.18539126217365265, -1.3296880722045898, 1.1588751077651978)]
    mesh = _mesh("/Mesh", [edge_on, degenerate, collinear, face_on])
    centre = (SIZE[0] / 2, SIZE[1] / 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning fails the test
        assert pick_mesh([mesh], np.eye(4)[None], mvp, centre, SIZE) == "/Mesh"
        assert pick_mesh([mesh], np.eye(4)[None], mvp, (5.0, 5.0), SIZE) is None  # a corner: nothing covers it
        assert pick_mesh([mesh], np.eye(4)[None], mvp, (121.27793171665799, 181.39915579226061), SIZE) is None
