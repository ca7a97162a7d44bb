"""`cooptraj mcap convert` then `cooptraj mcap predict`, read back with the Python `mcap`
package: every message validates against its channel's JSON schema, the SceneUpdate messages
against Foxglove's published `foxglove.SceneUpdate` schema (the copy in
crates/mcap-io/schemas, with its source), and the predictions at the scene's last history step
equal `cooptraj predict` on the same scene and options."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Any, Dict, List, Tuple

import jsonschema
import pytest
from conftest import MAPS, REPO, SCENES
from mcap.reader import make_reader

FOXGLOVE_SCHEMA = REPO / "crates" / "mcap-io" / "schemas" / "foxglove.SceneUpdate.json"
OPTIONS = ["--theta-gt", "1", "--theta-type", "0.5", "--theta-aoi", "--beta", "0.8", "--seed", "1"]


def read(path: Path) -> List[Tuple[str, str, str, str, bytes, bytes]]:
    """(topic, schema name, schema encoding, message encoding, schema data, message data)."""
    out = []
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            out.append(
                (
                    channel.topic,
                    schema.name,
                    schema.encoding,
                    channel.message_encoding,
                    schema.data,
                    message.data,
                )
            )
    return out


@pytest.fixture(scope="module")
def logs(cli: Path, tmp_path_factory: pytest.TempPathFactory) -> Dict[str, Any]:
    tmp = tmp_path_factory.mktemp("mcap")
    scene = SCENES / "2645.csv"
    run = lambda *args: subprocess.run(  # noqa: E731
        [cli, *map(str, args)], capture_output=True, text=True, check=True
    )
    run("mcap", "convert", scene, "--maps", MAPS, *OPTIONS, "-o", tmp / "drive.mcap")
    run("mcap", "predict", tmp / "drive.mcap", "--maps", MAPS, "-o", tmp / "out.mcap")
    run("predict", scene, "--maps", MAPS, *OPTIONS, "--out", tmp / "pred")
    return {
        "drive": read(tmp / "drive.mcap"),
        "out": read(tmp / "out.mcap"),
        "predict": json.loads((tmp / "pred" / "2645.json").read_text()),
    }


def test_every_message_validates_against_its_schema(logs: Dict[str, Any]) -> None:
    foxglove = json.loads(FOXGLOVE_SCHEMA.read_text())
    topics: Dict[str, int] = {}
    for topic, name, encoding, message_encoding, schema, data in logs["out"]:
        topics[topic] = topics.get(topic, 0) + 1
        assert (encoding, message_encoding) == ("jsonschema", "json"), topic
        document = json.loads(data)
        jsonschema.validate(document, json.loads(schema))
        if topic == "/cooptraj/scene":
            assert name == "foxglove.SceneUpdate"
            assert json.loads(schema) == foxglove, "the schema written is Foxglove's"
            jsonschema.validate(document, foxglove)
            ids = [e["id"] for e in document["entities"]]
            assert ids == ["lanes", "actors", "cooperative", "predictions"]
    assert topics["/cooptraj/objects"] == 50 and topics["/cooptraj/map"] == 1
    assert topics["/cooptraj/predictions"] == topics["/cooptraj/scene"] == 31
    # The output carries the input topics unchanged.
    drive = [m for m in logs["drive"]]
    copied = [m for m in logs["out"] if not m[0].startswith(("/cooptraj/pred", "/cooptraj/scene"))]
    assert copied == drive


def test_predictions_at_the_present_equal_cooptraj_predict(logs: Dict[str, Any]) -> None:
    first = next(json.loads(m[5]) for m in logs["out"] if m[0] == "/cooptraj/predictions")
    want = {a["track_id"]: a for a in logs["predict"]["actors"]}
    assert first["aoi"] == next(a["track_id"] for a in logs["predict"]["actors"] if a["aoi"])
    assert len(first["actors"]) == len(want)
    for actor in first["actors"]:
        w = want[actor["id"]]
        for got, exp in zip(actor["modes"], w["modes"]):
            assert abs(got["probability"] - exp["prob"]) < 1e-4
            for p, q in zip(got["points"], exp["traj"]):
                assert abs(p["x"] - q[0]) < 2e-3 and abs(p["y"] - q[1]) < 2e-3
