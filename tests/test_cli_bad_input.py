"""Bad input named in the issues: one line on stderr naming the problem, exit 2, no output."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from cli_run import run_cli
from data_paths import MAPS, data_file


def _png(path: Path, img: np.ndarray) -> Path:
    cv2.imwrite(str(path), img)
    return path


def _yaml(path: Path, **keys) -> Path:
    path.write_text("".join(f"{k}: {v}\n" for k, v in keys.items()))
    return path


def bad_inputs(tmp: Path) -> dict[str, tuple[list, str]]:
    """name -> (build-map arguments before -o, a word the message must contain)."""
    room = np.full((20, 20), 255, np.uint8)
    room[5:8, 5:8] = 0
    ok_png = _png(tmp / "room.png", room)
    (tmp / "text.png").write_text("this is not an image")
    yaml_ok = dict(
        image="room.png",
        resolution=0.05,
        origin="[0, 0, 0]",
        negate=0,
        occupied_thresh=0.65,
        free_thresh=0.196,
    )
    no_res = {k: v for k, v in yaml_ok.items() if k != "resolution"}
    return {
        "missing file": ([tmp / "nope.png"], "nope.png"),
        "not an image": ([tmp / "text.png"], "text.png"),
        "all obstacle": ([_png(tmp / "black.png", np.zeros((9, 9), np.uint8))], "free"),
        "all free": ([_png(tmp / "white.png", np.full((9, 9), 255, np.uint8))], "free"),
        "yaml missing key": ([_yaml(tmp / "nores.yaml", **no_res)], "resolution"),
        "yaml image missing": (
            [_yaml(tmp / "noimg.yaml", **{**yaml_ok, "image": "gone.png"})],
            "gone.png",
        ),
        "threshold above 1": ([ok_png, "--occupied-thresh", "1.5"], "thresh"),
        "threshold below 0": ([ok_png, "--free-thresh", "-0.1"], "thresh"),
        "free >= occupied": (
            [ok_png, "--occupied-thresh", "0.3", "--free-thresh", "0.6"],
            "thresh",
        ),
        "negative inflation": ([ok_png, "--inflate", "-1"], "inflate"),
        "geojson without boundary": ([_geojson(tmp / "nb.geojson")], "boundary"),
    }


def _geojson(path: Path) -> Path:
    box = [[[1, 1], [2, 1], [2, 2], [1, 2], [1, 1]]]
    path.write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {
                        "type": "Feature",
                        "properties": {"role": "obstacle"},
                        "geometry": {"type": "Polygon", "coordinates": box},
                    }
                ],
            }
        )
    )
    return path


CASES = [
    "missing file",
    "not an image",
    "all obstacle",
    "all free",
    "yaml missing key",
    "yaml image missing",
    "threshold above 1",
    "threshold below 0",
    "free >= occupied",
    "negative inflation",
    "geojson without boundary",
]


@pytest.mark.parametrize("case", CASES)
def test_build_map_bad_input(tmp_path, case):
    args, word = bad_inputs(tmp_path)[case]
    out = tmp_path / "out.cdtmap"
    code, stdout, err = run_cli("build-map", *args, "-o", out)
    assert code == 2, (case, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert word.lower() in lines[0].lower(), lines[0]
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.cdtmap")]


def test_output_folder_missing(tmp_path):
    code, _, err = run_cli("build-map", MAPS / "maze.png", "-o", tmp_path / "no" / "m.cdtmap")
    assert code == 2 and "does not exist" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("name", ["map_office.yaml", "map_office_raw.yaml"])
def test_real_yaml_with_broken_image_path(tmp_path, name):
    out = tmp_path / "m.cdtmap"
    code, _, err = run_cli("build-map", data_file(f"ros/turtlebot3/pr434_office/{name}"), "-o", out)
    assert code == 2 and "does not exist" in err and not out.exists()
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("content", [b"", b"\x00" * 64, b"not msgpack at all", b"\x93\x01\x02"])
def test_damaged_map_and_init_files(tmp_path, content):
    for suffix, cmd in ((".cdtmap", ["info"]), (".cdtinit", ["get-goal"])):
        f = tmp_path / f"bad{suffix}"
        f.write_bytes(content)
        extra = ["--goal", "1", "1"] if cmd == ["get-goal"] else []
        code, _, err = run_cli(*cmd, f, *extra)
        assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1
