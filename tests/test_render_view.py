"""render --crop / --window / --style plain: the picture shows the box asked for, plain leaves
out cells, cutlines, pieces and the legend but keeps the map and the paths."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from cli_run import error_line, run_cli

import cdt_cli
from cdt_cli.io.render import CUTLINE, OBSTACLE, PATH


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    """A 60 x 40 free room with a wall in it, inside a 400 x 300 blocked image."""
    d = tmp_path_factory.mktemp("view")
    img = np.zeros((300, 400), np.uint8)
    img[100:140, 200:260] = 255
    img[105:130, 228:231] = 0
    cv2.imwrite(str(d / "room.png"), img)
    m = cdt_cli.build_map(d / "room.png", simplify=0)
    m.save(d / "room.cdtmap")
    m.set_init((205.0, 110.0)).save(d / "room.cdtinit")
    return d


def _picture(d, *args):
    code, _, err = run_cli("render", d / "room.cdtmap", "-o", d / "out.png", *args)
    assert code == 0, err
    return cv2.imread(str(d / "out.png"))


def _share(img, colour) -> float:
    return float(np.all(img == np.array(colour, np.uint8), axis=-1).mean())


def test_crop_shows_the_free_space_box(room):
    whole = _picture(room, "--style", "plain")
    crop = _picture(room, "--style", "plain", "--crop")
    assert whole.shape[1] / whole.shape[0] == pytest.approx(400 / 300, rel=0.01)
    # the free room is 60 x 40 (plus a 2% margin on each side)
    assert crop.shape[1] / crop.shape[0] == pytest.approx(62.4 / 42.4, rel=0.02)
    assert _share(whole, OBSTACLE) > 0.9 > 0.2 > _share(crop, OBSTACLE)


def test_window_and_plain_style(room):
    goal = ("--goal", "255", "135")
    full = _picture(
        room, "--init", room / "room.cdtinit", *goal, "--window", "195", "95", "265", "145"
    )
    plain = _picture(
        room,
        "--init",
        room / "room.cdtinit",
        *goal,
        "--window",
        "265",
        "145",
        "195",
        "95",
        "--style",
        "plain",
    )
    assert plain.shape[1] / plain.shape[0] == pytest.approx(70 / 50, rel=0.01)
    assert full.shape[0] > plain.shape[0]  # the legend strip
    assert _share(full, CUTLINE) > 0 and _share(plain, CUTLINE) == 0
    assert _share(plain, PATH) > 0


@pytest.mark.parametrize(
    "args, message",
    [
        (("--window", "1", "2", "1", "5"), "has no area"),
        (("--window", "1", "2", "x", "5"), "--window must be two numbers"),
        (("--crop", "--window", "0", "0", "5", "5"), "exclude each other"),
        (("--style", "fancy"), "is not one of"),
    ],
)
def test_bad_views_are_one_line_errors(room, args, message):
    code, _, err = run_cli("render", room / "room.cdtmap", "-o", room / "bad.png", *args)
    assert message in error_line(code, err)
