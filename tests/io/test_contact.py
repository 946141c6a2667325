"""--tolerance auto, --normalize and the importers' quantisation defaults (issue #18)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from parcc import Box, Scene, Space, load_scenes
from parcc.cli import main
from parcc.io import ImportOptions, coco_to_scenes
from parcc.io.common import decimals, quantisation
from parcc.io.contact import estimate_tolerance, facing_gaps, normalize_scene, prepare_scenes
from parcc.io.yolo import yolo_text_to_scene

REPO = Path(__file__).resolve().parents[2]
PUBLAYNET = REPO / "examples" / "publaynet" / "samples.json"


def _column(gaps, rng_x=0.0, height=5.0, width=8.0):
    """A stack of boxes with the given vertical gaps between them (x extents overlap: they face)."""
    objs, y = [], 1.0
    for i, g in enumerate([0.0, *gaps]):
        y += g
        objs.append(Box(f"b{i}", "B", rng_x + width / 2, y + height / 2, width, height))
        y += height
    return objs, y


def _scenes(gap_lists, tolerance=1e-9):
    out = []
    for gaps in gap_lists:
        objs, top = _column(gaps)
        out.append(Scene(Space(0, 0, 20, top + 1), tuple(objs), tolerance))
    return out


def test_facing_gaps_are_the_nearest_per_side():
    a = Box("a", "A", 5, 5, 2, 2)          # x 4..6, y 4..6
    b = Box("b", "B", 5, 9, 2, 2)          # 2 above a
    c = Box("c", "C", 5, 14, 2, 2)         # 3 above b: not a's nearest
    d = Box("d", "D", 9, 5, 2, 2)          # 2 east of a
    e = Box("e", "E", 20, 20, 1, 1)        # faces nothing
    g = facing_gaps([Scene(Space(0, 0, 30, 30), (a, b, c, d, e))])
    # a-b 2 (a's N, b's S), b-c 3, a-d 2: each facing pair once
    assert sorted(g.tolist()) == [2, 2, 3]


@settings(max_examples=40, deadline=None)
@given(tau=st.floats(0.5, 6.0), seed=st.integers(0, 10_000))
def test_recovers_the_contact_gap_of_a_known_mixture(tau, seed):
    # Contacts: gaps uniform on [0, tau]; apart: tau + exponential of mean 15 tau.
    rng = np.random.default_rng(seed)
    contact = rng.uniform(0, tau, 60)
    apart = tau + rng.exponential(15 * tau, 40)
    gaps = rng.permutation(np.concatenate([contact, apart]))
    scenes = _scenes([gaps[i:i + 10].tolist() for i in range(0, 100, 10)])
    est = estimate_tolerance(scenes)
    assert est.found
    # Sixty uniform contacts can be sparse at the top: seed 8697 (tau 1) has 0.78, then 0.89, 0.98 and 0.99,
    # and the likelier split is at 0.78. So the bound below allows a few spacings of the top contacts.
    assert 0.7 * tau <= est.tolerance <= 1.25 * tau + 0.5, est.describe()
    assert str(round(est.tolerance, 1))[:3] in est.describe() or f"{est.tolerance:.4g}" in est.describe()


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), q=st.sampled_from([1e-9, 0.02]))
def test_exact_contacts_give_the_floor(seed, q):
    rng = np.random.default_rng(seed)
    gaps = np.where(rng.random(60) < 0.5, 0.0, rng.exponential(20.0, 60))
    est = estimate_tolerance(_scenes([gaps[i:i + 10].tolist() for i in range(0, 60, 10)], tolerance=q))
    # The floor, or (when an apart gap falls by chance just above it) no further than the smallest
    # apart gap: never into the apart ones.
    apart = gaps[gaps > q]
    assert est.tolerance == q or est.tolerance <= apart.min() + 1e-12, est.describe()


def test_no_contacts_give_the_floor_all_but_rarely():
    """Apart only: gaps exponential from 0, no excess of small gaps.

    The split must gain more log-likelihood than chance would give, so a contact gap found in such data is
    rare, not impossible: of seeds 0-1999, only 1428 found one (33 of its 200 gaps fell in [0, 1.39]). As a
    Hypothesis property over random seeds this failed about one run in seventy; the rate is what is tested.
    """
    found = []
    for seed in range(400):
        rng = np.random.default_rng(seed)
        gaps = rng.exponential(20.0, 200)
        est = estimate_tolerance(_scenes([gaps[i:i + 10].tolist() for i in range(0, 200, 10)]))
        if est.found:
            found.append(seed)
            continue
        assert est.tolerance == 1e-9 and "no excess of small gaps" in est.describe(), est.describe()
    assert len(found) <= 4, found          # at most 1 % (seeds 0-1999: 0.05 %)


def test_too_few_gaps_keep_the_floor():
    est = estimate_tolerance(_scenes([[1.0, 2.0]]))
    assert est.tolerance == 1e-9 and "fewer than" in est.describe()


def test_publaynet_contact_gap_learns_the_caption_rules(capsys):
    # examples/publaynet (CDLA-Permissive): 20 pages of five sizes, 2-decimal pixel boxes.
    scenes = coco_to_scenes(json.loads(PUBLAYNET.read_text()))
    assert {s.tolerance for s in scenes} == {0.02}
    out, est = prepare_scenes(scenes, tolerance="auto")
    assert est is not None and est.found
    # The caption gaps reach 11.2 px (figures) and 7 px (tables); the apart gaps start beyond 26 px.
    assert 11.5 <= est.tolerance <= 24.5, est.describe()
    assert all(s.tolerance == est.tolerance for s in out)


def test_normalize_maps_onto_the_unit_square_and_scales_the_tolerance():
    s = Scene(Space(10, 20, 110, 220), (Box("a", "A", 60, 120, 10, 20),), 4.0)
    n = normalize_scene(s)
    assert n.space == Space(0, 0, 1, 1)
    o = n.objects[0]
    assert (o.x, o.y, o.width, o.height) == (0.5, 0.5, 0.1, 0.1)
    assert n.tolerance == 4.0 / 100


def test_quantisation_of_decimals():
    assert decimals(12) == 0 and decimals(12.5) == 1 and decimals(0.25) == 2 and decimals("0.123456") == 6
    assert decimals("3.10") == 2 and decimals("0.500000") == 6 and decimals(1e-05) == 5
    assert quantisation(0) is None and quantisation(2) == 0.02
    assert math.isclose(quantisation(6, 640), 2 * 640e-6)


def test_importers_default_tolerance_covers_their_rounding():
    whole = coco_to_scenes({"images": [{"id": 1, "width": 10, "height": 10}], "categories": [{"id": 1, "name": "a"}],
                            "annotations": [{"id": 1, "image_id": 1, "category_id": 1, "bbox": [0, 0, 2, 2]}]})
    assert whole[0].tolerance == 1e-9
    two = coco_to_scenes({"images": [{"id": 1, "width": 10, "height": 10}], "categories": [{"id": 1, "name": "a"}],
                          "annotations": [{"id": 1, "image_id": 1, "category_id": 1, "bbox": [0.25, 0, 2, 2.5]}]})
    assert two[0].tolerance == 0.02
    assert coco_to_scenes({"images": [{"id": 1, "width": 10, "height": 10}], "categories": [],
                           "annotations": []}, ImportOptions(tolerance=3))[0].tolerance == 3
    y = yolo_text_to_scene("0 0.500000 0.250000 0.200000 0.100000\n", ["cup"], (640, 480))
    assert math.isclose(y.tolerance, 2e-6 * 640)
    # whole pixels written as floats, as many tools write them, are whole pixels (they were read as tenths)
    floats = coco_to_scenes({"images": [{"id": 1, "width": 10, "height": 10}], "categories": [{"id": 1, "name": "a"}],
                             "annotations": [{"id": 1, "image_id": 1, "category_id": 1, "bbox": [0.0, 3.0, 2.0, 2.0]}]})
    assert floats[0].tolerance == 1e-9


def test_import_auto_prints_why_and_writes_it(tmp_path, capsys):
    out = tmp_path / "pages.json"
    assert main(["import", "--from", "coco", str(PUBLAYNET), "--tolerance", "auto", "-o", str(out)]) == 0
    err = capsys.readouterr().err
    line = next(l for l in err.splitlines() if "tolerance auto" in l)
    assert "nearest facing-edge gaps" in line and "log-likelihood" in line
    value = float(line.split("tolerance auto: ")[1].split(":")[0])
    assert all(math.isclose(s.tolerance, value, rel_tol=1e-3) for s in load_scenes(out))


def test_import_normalize(tmp_path, capsys):
    out = tmp_path / "rel.json"
    assert main(["import", "--from", "coco", str(PUBLAYNET), "--normalize", "-o", str(out)]) == 0
    scenes = load_scenes(out)
    assert all(s.space == Space(0, 0, 1, 1) for s in scenes)
    assert all(0 <= o.xmin and o.xmax <= 1 + 1e-9 for s in scenes for o in s.objects)
