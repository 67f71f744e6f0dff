"""The frame bridge's tolerances at their edges and two of its less travelled paths, on the
small frame of ``test_frame_tables.py`` (two beams along x, a truss): deck nodes exactly
1e-9 m apart or out of order (a pier's two bearings at one x), a deck exactly 1e-9 m out of
line, a link cycle (refused under ``bridge.links``), a vecxz given at scale, and a member
along y with the default orientation."""

from __future__ import annotations

import numpy as np
import pytest

from tests.core.test_frame_tables import BAR, BASE, BOX, E3, N3
from ttbs.errors import CaseError
from ttbs.model.bridges3d import frame_bridge


def test_deck_nodes_within_a_nanometre_are_one_place() -> None:
    """Deck 1, 5, 2, 3 with node 5 at x = 1e-9 m (exactly the tolerance past node 1), beams
    1-2, 5-2, 2-3 and none between 1 and 5: accepted (two nodes at one x need no beam between
    them), and the deck line has the two elements 5-2 and 2-3 (none of 1e-9 m). Node 5 at
    x = -1e-9 (exactly the tolerance before node 1) is in order too."""
    for x5, x0 in ((1e-9, [1e-9, 10.0]), (-1e-9, [-1e-9, 10.0])):
        sub = frame_bridge(**{**BASE, "nodes": [*N3, (5, x5, 0.0, 0.0)],
                              "elements": [*E3, (4, "beam", 5, 2, "box")],
                              "supports": [{"node": 1}, {"node": 3}, {"node": 5}],
                              "deck": [1, 5, 2, 3]})
        ln = sub.line("deck")
        np.testing.assert_array_equal(ln.x0, x0)
        np.testing.assert_allclose(ln.length, [10.0 - x5, 10.0], rtol=1e-15)


def test_a_short_deck_is_straight_within_a_nanometre() -> None:
    """A deck of 1 m (nodes at 0, 0.5 and 1 m): the straightness tolerance is 1e-9 m (its
    floor: ``1e-9 max(1, |x|)``); the middle node exactly 1e-9 off the axis is accepted, 1.5e-9
    off is refused (the message whole)."""
    def frame(y: float):  # noqa: ANN202
        nodes = [(1, 0.0, 0.0, 0.0), (2, 0.5, y, 0.0), (3, 1.0, 0.0, 0.0)]
        return frame_bridge(nodes=nodes, elements=E3[:2], sections=[BOX],
                            supports=[{"node": 1}, {"node": 3}], deck=[1, 2, 3])

    assert frame(1e-9).n == 6
    with pytest.raises(CaseError) as exc:
        frame(1.5e-9)
    assert (exc.value.key, exc.value.message) == (
        "bridge.deck", "the deck axis must be straight along x (all its nodes at one y)")


def test_a_cycle_of_links_is_refused_under_links() -> None:
    """Node 5 (at node 4) the slave of node 4 and node 4 the slave of node 5, in ``uz``
    (each a slave once, each link valid alone): the
    numbering finds the cycle; the refusal comes under ``bridge.links``, its message whole."""
    with pytest.raises(CaseError) as exc:
        frame_bridge(**{**BASE, "nodes": [*N3, (5, 10.0, 2.0, 0.0)],
                        "links": [{"master": 4, "slave": 5, "kinds": "uz"},
                                  {"master": 5, "slave": 4, "kinds": "uz"}]})
    assert (exc.value.key, exc.value.message) == (
        "bridge.links", "constraints form a cycle (a slave is its own master)")


def test_a_member_along_y_takes_the_vertical_orientation() -> None:
    """A beam from node 2 along y (to node 4, in place of the truss), unequal ``Iy``,
    ``Iz``: its default orientation vector is +z, the same stiffness as with ``vecxz = [0, 0,
    1]`` given, and another than with ``[1, 0, 1]`` given (its local axes turned by 45
    degrees: the two bending stiffnesses swap parts)."""
    def K(vecxz):  # noqa: ANN001, ANN202
        sec = BOX if vecxz is None else {**BOX, "name": "box2", "vecxz": vecxz}
        elements = [*E3[:2], (3, "beam", 2, 4, sec["name"])]
        return frame_bridge(**{**BASE, "elements": elements, "sections": [BOX, BAR, sec]
                               if vecxz is not None else [BOX, BAR],
                               "supports": [{"node": 1}, {"node": 3}, {"node": 4}]}
                            ).K.toarray()

    default = K(None)
    np.testing.assert_array_equal(default, K([0.0, 0.0, 1.0]))
    np.testing.assert_array_equal(default, K([0.0, 0.0, 5.0]))
    assert np.abs(default - K([1.0, 0.0, 1.0])).max() > 1e-3 * np.abs(default).max()


def test_a_vecxz_parallel_to_its_member_at_any_scale_is_refused() -> None:
    """A vertical beam (node 2 to a node 5 m above it) with ``vecxz = [1e-4, 0, 1e3]``: 1e-7
    rad from the member, parallel within the 1e-6 rad of the test whatever its length: refused
    (the message whole); ``[1e-2, 0, 1]`` (1e-2 rad) is accepted, and so is a vector at exactly
    1e-6 (the bound is strict)."""
    def frame(vecxz):  # noqa: ANN001, ANN202
        sec = {**BOX, "name": "post", "vecxz": vecxz}
        return frame_bridge(**{**BASE, "nodes": [*N3, (5, 10.0, 0.0, 5.0)],
                               "elements": [*E3, (4, "beam", 2, 5, "post")],
                               "sections": [BOX, BAR, sec],
                               "supports": [{"node": 1}, {"node": 3}, {"node": 5}]})

    assert frame([1e-2, 0.0, 1.0]).n > 0
    # exactly at the bound: the sine of [a, 0, 1] with the member (0, 0, 1) is 1e-6 to the
    # last bit for this a (found by search); the test is ``< 1e-6``, so it is accepted
    at = np.array([1.0000000000005e-06, 0.0, 1.0])
    assert np.linalg.norm(np.cross(at / np.linalg.norm(at), [0.0, 0.0, 1.0])) == 1e-6
    assert frame(list(at)).n > 0
    with pytest.raises(CaseError) as exc:
        frame([1e-4, 0.0, 1e3])
    assert (exc.value.key, exc.value.message) == (
        "bridge.elements", "row 4 (id 4): vecxz of section 'post' is parallel to the element")
