"""The report map's route and labels: the start and end labels sit clear of the hotspot numbers
and of each other; the route's dark outline is one collection under the coloured one."""

from __future__ import annotations

import numpy as np
import pytest

from riskroute.outputs.report.map_figure import LABEL_PLACES, MapLayers, draw_map, label_offset


def _layers(hotspots: list[tuple[float, float, str]]) -> MapLayers:
    edges = np.linspace(0.0, 1000.0, 11)
    centres = (edges[:-1] + edges[1:]) / 2
    px, py = np.meshgrid(edges, edges)
    ix, iy = np.meshgrid(centres, centres)
    probability = np.exp(-((ix - 500.0) ** 2 + (iy - 500.0) ** 2) / 2e4)
    route = np.array([[100.0, 100.0], [900.0, 900.0], [900.0, 120.0]])
    return MapLayers(
        extent=(0.0, 1000.0, 0.0, 1000.0),
        pop_x=px,
        pop_y=py,
        pop_density_km2=np.full((10, 10), 500.0),
        impact_x=ix,
        impact_y=iy,
        impact_probability=probability / probability.sum(),
        seg_x=np.stack([route[:-1, 0], route[1:, 0]], axis=1),
        seg_y=np.stack([route[:-1, 1], route[1:, 1]], axis=1),
        seg_rate_over_target=np.array([0.5, 0.05]),
        worst_xy=(900.0, 900.0),
        hotspots_xy=hotspots,
        north_angle_deg=0.0,
        crs_label="a test frame",
    )


def _boxes(figure):
    figure.canvas.draw()
    ax = figure.axes[0]
    texts = {t.get_text(): t for t in ax.texts}
    start = texts["start"].get_window_extent()
    end = texts["end"].get_window_extent()
    circles = [
        t.get_bbox_patch().get_window_extent() for t in ax.texts if t.get_bbox_patch() is not None
    ]
    return start, end, circles, texts


@pytest.mark.parametrize("dx, dy", [(14.0, 10.0), (-14.0, 10.0), (14.0, -6.0), (0.0, 10.0)])
def test_a_hotspot_where_the_start_label_would_go_moves_the_label(dx, dy):
    """A hotspot number drawn where the label would be (dx, dy points from the start): the
    label goes to another side, its drawn box off the number's circle."""
    pt_per_m = 72.0 * (7.0 - 0.7) / 1000.0
    spot = (100.0 + dx / pt_per_m, 100.0 + dy / pt_per_m, "3")
    figure = draw_map(_layers([spot]), 1e-6)
    start, end, circles, _ = _boxes(figure)
    assert circles, "the hotspot is drawn"
    for circle in circles:
        assert not start.overlaps(circle)
    assert not end.overlaps(circle) and not start.overlaps(end)


def test_without_a_hotspot_nearby_the_start_label_is_up_and_right():
    figure = draw_map(_layers([(600.0, 600.0, "1")]), 1e-6)
    _, _, _, texts = _boxes(figure)
    assert texts["start"].get_position() == (6.0, 6.0)  # the first place of LABEL_PLACES


def test_the_label_takes_the_clearest_place_when_every_place_is_covered():
    """A 40 pt disc on the marker covers every place; the side places (8 pt out) keep the label
    farthest from its centre (the corner ones reach to 7.5 and 6.5 pt), the first of them wins."""
    assert all(
        label_offset((0.0, 0.0), "start", [(0.0, 0.0, 1.0)], 1.0) == LABEL_PLACES[0]
        for _ in range(1)
    )  # nothing covered: the first place
    place = label_offset((0.0, 0.0), "start", [(0.0, 0.0, 40.0)], 1.0)
    assert place == (8.0, -2.5, "left")
    assert place in LABEL_PLACES


def test_the_route_outline_is_one_collection_under_the_coloured_route():
    """One draw each, the outline below (a stroke path effect drew every piece on its own and
    put each piece's outline over the previous piece's colour at the joints)."""
    from matplotlib.collections import LineCollection
    from matplotlib.colors import to_hex

    figure = draw_map(_layers([]), 1e-6)
    lines = [c for c in figure.axes[0].collections if isinstance(c, LineCollection)]
    route = [c for c in lines if len(c.get_segments()) == 2]  # the two pieces of the route
    outline = [c for c in route if to_hex(c.get_colors()[0]) == "#202020"]
    coloured = [c for c in route if c not in outline]
    assert len(outline) == 1 and len(coloured) == 1
    assert outline[0].get_zorder() < coloured[0].get_zorder()
    assert outline[0].get_linewidths()[0] > coloured[0].get_linewidths()[0]
    assert not coloured[0].get_path_effects()
