"""Feature labels placed clear of the geometry (pure numpy, no GL): the preferred spot when it is free, else the
first free candidate around the marker, never on another label, and the least covered spot when none is free."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from usdretime.viewer import geometry as g
from usdretime.viewer import picture as pic
from usdretime.viewer.labels import candidates, dense_points, overlap_area, place_labels, rect_at

SIZE = (6.6, 11.0)  # one digit at 11 pixels
CLEAR = 9.0


def _place(anchor, pref=(0.0, -20.0), **kw):
    return place_labels(np.array([anchor], float), np.array([SIZE]), np.array([pref]), CLEAR, **kw)[0]


def test_a_label_with_nothing_in_the_way_sits_at_its_preferred_offset():
    np.testing.assert_allclose(_place((100.0, 100.0)), (100.0, 80.0))


def test_a_label_whose_preferred_spot_is_on_a_backdrop_rect_moves_to_a_free_one():
    bar = np.array([[60.0, 60.0, 140.0, 90.0]])  # a word bar under the marker
    c = _place((100.0, 100.0), obstacles=bar)
    assert overlap_area(rect_at(c, SIZE), bar)[0] == 0.0
    assert c[1] > 90.0  # above the bar, the only side near the marker that is free


def test_a_label_moves_off_a_curve_drawn_through_its_preferred_spot():
    line = np.array([[0.0, 80.0], [200.0, 80.0]])
    c = _place((100.0, 100.0), polylines=[line])
    x0, y0, x1, y1 = rect_at(c, SIZE)
    along = np.column_stack([np.linspace(0, 200, 2001), np.full(2001, 80.0)])
    assert not ((along[:, 0] >= x0) & (along[:, 0] <= x1) & (along[:, 1] >= y0) & (along[:, 1] <= y1)).any()
    assert not np.allclose(c, (100.0, 80.0))


def test_labels_of_markers_side_by_side_do_not_overlap():
    anchors = np.array([[100.0, 100.0], [104.0, 100.0], [108.0, 100.0]])
    sizes = np.array([SIZE] * 3)
    got = place_labels(anchors, sizes, np.array([(0.0, -20.0)] * 3), CLEAR)
    rects = [rect_at(c, s) for c, s in zip(got, sizes)]
    for i in range(3):
        for j in range(i + 1, 3):
            assert overlap_area(rects[i], rects[j][None])[0] == 0.0, (i, j, got)


def test_when_every_spot_is_covered_the_least_covered_candidate_is_taken():
    anchor, pref = (100.0, 100.0), (0.0, -20.0)
    wall = np.array([[0.0, 0.0, 200.0, 200.0], [0.0, 0.0, 200.0, 101.0]])  # everything; below the marker twice over
    c = _place(anchor, pref, obstacles=wall)
    tries = candidates(anchor, SIZE, pref, CLEAR)
    assert any(np.allclose(c, t) for t in tries)
    assert c[1] > 101.0 + SIZE[1] / 2  # above the second wall, where only the first covers it


def test_a_label_stays_inside_the_bounds_when_a_spot_inside_is_free():
    c = _place((100.0, 5.0), bounds=(0.0, 0.0, 400.0, 300.0))  # the preferred spot (below) is off the view
    r = rect_at(c, SIZE)
    assert r[0] >= 0.0 and r[1] >= 0.0 and r[2] <= 400.0 and r[3] <= 300.0


def test_dense_points_keep_the_polylines_points_and_leave_no_gap_wider_than_the_step():
    line = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 7.0], [10.0, 7.0], [-3.0, 20.0]])
    pts = dense_points(line, 2.0)
    assert np.allclose(pts[0], line[0]) and np.allclose(pts[-1], line[-1])
    assert all(np.hypot(*(pts - p).T).min() < 1e-9 for p in line)  # every corner is kept
    assert np.hypot(*np.diff(pts, axis=0).T).max() <= 2.0 + 1e-9


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 300), st.floats(0, 300), st.floats(4, 60), st.floats(4, 60)), max_size=12),
       st.tuples(st.floats(40, 260), st.floats(40, 260)))
def test_a_free_candidate_is_always_found_when_one_exists(boxes, anchor):
    obstacles = np.array([(x, y, x + w, y + h) for x, y, w, h in boxes]).reshape(-1, 4)
    c = _place(anchor, obstacles=obstacles)
    grown = rect_at(c, SIZE) + np.array([-3.0, -3.0, 3.0, 3.0])
    free = [t for t in candidates(anchor, SIZE, (0.0, -20.0), CLEAR)
            if not overlap_area(rect_at(t, SIZE) + np.array([-3.0, -3.0, 3.0, 3.0]), obstacles).sum()]
    if free:
        assert overlap_area(grown, obstacles).sum() == 0.0
        np.testing.assert_allclose(c, free[0])  # the first free one, in the candidates' order


def test_match_rows_draws_each_label_inside_the_rect_label_centers_gives():
    path = np.column_stack([np.linspace(0, 300, 61), 100 + 40 * np.sin(np.linspace(0, 6, 61))])
    feats = [type("F", (), {"index": i})() for i in (0, 15, 30, 45, 60)]
    bars = np.array([[20.0, 40.0, 120.0, 70.0], [150.0, 40.0, 280.0, 70.0]])
    pf, _ = pic.feature_spots(path, feats, None, [])
    (p_at, _), rects = pic.label_centers(path, pf, None, None, bars, (0, 0, 320, 200))
    assert len(rects) == 5 and not any(overlap_area(r, bars).sum() for r in rects)
    rows = pic.match_rows(path, feats, None, [], True, backdrop=bars, bounds=(0, 0, 320, 200))
    ring = g.rings(pf, pic.MARKER_RADIUS - 2.5, pic.MARKER_RADIUS, pic.PATH_FEATURE)
    glyphs = rows[len(ring):, :2]  # after the rings: the numbers' cells
    inside = np.zeros(len(glyphs), dtype=bool)
    for r in rects:
        inside |= (glyphs[:, 0] >= r[0] - 1e-3) & (glyphs[:, 0] <= r[2] + 1e-3) & (glyphs[:, 1] >= r[1] - 1e-3) & (glyphs[:, 1] <= r[3] + 1e-3)  # float32 rows
    assert inside.all()
