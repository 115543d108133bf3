"""The world file: its checks, the clearance maths and the pieces' volumes."""

import copy
import json
import math
import unittest
from pathlib import Path

import numpy as np

import worlds
from apo_mujoco.world import Piece, WorldError, from_document, load, parse, vertices_of

EXAMPLES = Path(__file__).resolve().parent.parent / "worlds"


def extent(pieces):
    corners = np.vstack([p.vertices for p in pieces])
    return corners.min(axis=0), corners.max(axis=0)


class Checks(unittest.TestCase):
    def refused(self, document, *words):
        with self.assertRaises(WorldError) as caught:
            from_document(document)
        message = str(caught.exception)
        for word in words:
            self.assertIn(word, message)
        self.assertNotIn("\n", message)
        return message

    def test_the_shipped_examples_load(self):
        for path in sorted(EXAMPLES.glob("*.json")):
            with self.subTest(path=path.name):
                world = load(path)
                self.assertIsNotNone(world.start)
                self.assertGreater(world.held.volume(), 0)

    def test_a_good_document_reads_back(self):
        world = from_document(worlds.box_on_table(height=3, friction=0.4))
        self.assertEqual(world.environment.name, "table")
        self.assertEqual(world.held.name, "box")
        self.assertEqual(world.start, (0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 1.0))
        self.assertEqual(world.friction, 0.4)
        self.assertAlmostEqual(world.held.volume(), 20.0**3, places=6)

    def test_start_and_friction_are_optional_and_unknown_fields_ignored(self):
        document = worlds.world(worlds.TABLE, worlds.CUBE)
        document["comment"] = "written by hand"
        world = from_document(document)
        self.assertIsNone(world.start)
        self.assertIsNone(world.friction)

    def test_the_header_is_checked(self):
        good = worlds.box_on_table()
        for field, value, word in (
            ("format", "apo-scene", "format"),
            ("version", 2, "version"),
            ("version", True, "version"),
            ("units", "m", "units"),
        ):
            with self.subTest(field=field, value=value):
                bad = dict(good, **{field: value})
                self.refused(bad, word)

    def test_faults_in_pieces_name_the_field(self):
        good = worlds.box_on_table()
        cases = []
        bad = copy.deepcopy(good)
        bad["held"]["pieces"][0]["vertices"][2] = [1, 2]
        cases.append((bad, "held.pieces[0].vertices[2]"))
        bad = copy.deepcopy(good)
        bad["held"]["pieces"][0]["planes"][1][0] = "1"
        cases.append((bad, "held.pieces[0].planes[1]"))
        bad = copy.deepcopy(good)
        bad["environment"]["pieces"][0]["outer"].pop()
        cases.append((bad, "environment.pieces[0].outer"))
        bad = copy.deepcopy(good)
        bad["held"]["pieces"][0]["planes"][0][:3] = [-2, 0, 0]
        cases.append((bad, "normal has length 2"))
        bad = copy.deepcopy(good)
        bad["held"]["pieces"][0]["vertices"][0] = [-11, -10, 0]
        cases.append((bad, "outside planes[0]"))
        bad = copy.deepcopy(good)
        bad["held"]["pieces"] = []
        cases.append((bad, "held.pieces"))
        bad = copy.deepcopy(good)
        del bad["environment"]
        cases.append((bad, "environment"))
        bad = copy.deepcopy(good)
        bad["start"] = [0, 0, 0, 0, 0, 0, 2]
        cases.append((bad, "quaternion has length 2"))
        bad = copy.deepcopy(good)
        bad["friction"] = -0.1
        cases.append((bad, "negative"))
        bad = copy.deepcopy(good)
        bad["held"]["pieces"][0]["outer"][0] = 1
        cases.append((bad, "true/false"))
        for document, word in cases:
            with self.subTest(word=word):
                self.refused(document, word)

    def test_a_flat_piece_is_refused(self):
        flat = worlds.box([-10, -10, 0], [10, 10, 0])
        self.refused(worlds.world(worlds.TABLE, [flat]), "flat")

    def test_text_that_is_not_a_world(self):
        for text, word in (
            ("", "not JSON"),
            ("{", "not JSON"),
            ("[1, 2]", "top level"),
            (json.dumps(worlds.box_on_table(friction=0.25)).replace("0.25", "NaN"), "NaN"),
            (json.dumps(worlds.box_on_table(friction=0.25)).replace("0.25", "1e999"), "finite"),
        ):
            with self.subTest(text=text[:20]):
                with self.assertRaises(WorldError) as caught:
                    parse(text)
                self.assertIn(word, str(caught.exception))

    def test_a_missing_file(self):
        with self.assertRaises(WorldError) as caught:
            load(EXAMPLES / "no-such-world.json")
        self.assertIn("no such file", str(caught.exception))


class Clearance(unittest.TestCase):
    def test_a_cube_is_made_smaller_by_the_clearance(self):
        world = from_document(worlds.box_on_table()).with_clearance(0.2)
        (piece,) = world.held.pieces
        low, high = extent([piece])
        np.testing.assert_allclose(high - low, [19.8, 19.8, 19.8], atol=1e-12)
        np.testing.assert_allclose(low, [-9.9, -9.9, 0.1], atol=1e-12)
        self.assertEqual(len(piece.vertices), 8)
        self.assertAlmostEqual(piece.volume(), 19.8**3, places=6)
        # The environment keeps its size.
        np.testing.assert_array_equal(world.environment.pieces[0].vertices, worlds.TABLE[0]["vertices"])

    def test_internal_cuts_move_out_and_the_concave_corner_stays_sharp(self):
        world = from_document(worlds.t_peg_over_u_block()).with_clearance(0.2)
        stem, head = world.held.pieces
        stem_low, stem_high = extent([stem])
        head_low, head_high = extent([head])
        # The stem is 0.1 mm thinner on each side; its top is an internal cut and moves up as
        # far as the head's underside moves up.
        np.testing.assert_allclose(stem_low, [-17.4, -34.9, -17.4], atol=1e-12)
        np.testing.assert_allclose(stem_high, [17.4, 35.1, 17.4], atol=1e-12)
        np.testing.assert_allclose(head_low, [-34.9, 35.1, -17.4], atol=1e-12)
        np.testing.assert_allclose(head_high, [34.9, 52.9, 17.4], atol=1e-12)
        # Each piece is still a box (its corners are exact plane intersections), so the
        # concave corner between the stem's side and the head's underside stays a sharp right
        # angle: nothing is rounded or bevelled, as offsetting the outline would.
        for piece in (stem, head):
            self.assertEqual(len(piece.vertices), 8)
        side, underside = stem.planes[1], head.planes[2]  # the stem's +x, the head's -y
        self.assertEqual(float(np.dot(side[:3], underside[:3])), 0.0)
        self.assertAlmostEqual(side[3], 17.4)
        self.assertAlmostEqual(-underside[3], 35.1)
        # The head's underside is (partly) outer and moves in; the stem's top, an internal cut,
        # moves out: the two still meet, so no slit opens inside the part.
        self.assertAlmostEqual(head_low[1] - stem_high[1], 0.0)

    def test_vertices_from_planes_of_a_tilted_wedge(self):
        # A wedge: the unit cube cut by the plane x + z <= 1; its corners are 6 of the cube's.
        planes = np.array(
            [[-1, 0, 0, 0], [0, -1, 0, 0], [0, 1, 0, 1], [0, 0, -1, 0], [1 / math.sqrt(2), 0, 1 / math.sqrt(2), 1 / math.sqrt(2)]]
        )
        corners = vertices_of(planes)
        self.assertEqual(len(corners), 6)
        piece = Piece(vertices=corners, planes=planes, outer=(True,) * 5)
        self.assertAlmostEqual(piece.volume(), 0.5, places=9)

    def test_a_clearance_that_leaves_nothing_is_refused(self):
        with self.assertRaises(WorldError) as caught:
            from_document(worlds.box_on_table()).with_clearance(25.0)
        self.assertIn("held.pieces[0]", str(caught.exception))


if __name__ == "__main__":
    unittest.main()
