"""``cooptraj.per_scene_file`` reads back what ``evaluate`` writes (a round trip through
:func:`cooptraj.evaluate.tables.per_scene_csv`) and refuses what it does not."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from cooptraj.evaluate.configs import CONST_VELOCITY_CONFIG, TABLE_CONFIGS
from cooptraj.evaluate.runs import ConfigResult
from cooptraj.evaluate.tables import per_scene_csv
from cooptraj.nn.metrics import AoiErrors
from cooptraj.per_scene_file import read_eval_json, read_per_scene


def _errors(seed: int, n: int) -> AoiErrors:
    g = torch.Generator().manual_seed(seed)
    ade, fde = torch.rand(n, generator=g) * 5, torch.rand(n, generator=g) * 9
    return AoiErrors(ade, fde, fde > 2, fde + 0.5)


def test_a_written_table_reads_back_to_six_decimals(tmp_path: Path) -> None:
    names = ["1", "35", "2645"]
    results = [
        (c, ConfigResult(c, _errors(2 * i, 3), _errors(2 * i + 1, 3), names, 3))
        for i, c in enumerate([TABLE_CONFIGS[0], TABLE_CONFIGS[3], CONST_VELOCITY_CONFIG])
    ]
    path = tmp_path / "per_scene.csv"
    path.write_text(per_scene_csv(results))
    table = read_per_scene(path)
    assert table.scenes == names
    i_config, iv, cv = (r for _, r in results)
    np.testing.assert_allclose(table.column("I minFDE@6"), i_config.k6.fde.numpy(), atol=5e-7)
    np.testing.assert_allclose(table.column("IV minADE@1"), iv.k1.ade.numpy(), atol=5e-7)
    np.testing.assert_allclose(
        table.column("const-velocity minFDE@1"), cv.k1.fde.numpy(), atol=5e-7
    )
    assert "const-velocity minFDE@6" not in table.columns  # K = 1 only
    with pytest.raises(ValueError, match="no column 'II minFDE@6', give"):
        table.column("II minFDE@6", ", give another")
    assert read_eval_json(path) is None


@pytest.mark.parametrize(
    "text, why",
    [
        ("", "its first column is not 'scene'"),
        ("name,I minFDE@6\n1,2\n", "its first column is not 'scene'"),
        ("scene,I minFDE@6\n", "no scene rows"),
        ("scene,I minFDE@6\n1,2,3\n", "line 2 has 3 fields, the header 2"),
        ("scene,I minFDE@6\n1,x\n", "line 2, column 'I minFDE@6': 'x' is not a number"),
        ("scene,I minFDE@6\n1,2\n2,inf\n", "line 3, column 'I minFDE@6' is inf"),
        ("scene,I minFDE@6\n1,2\n1,3\n", "scene '1' appears more than once"),
    ],
)
def test_a_bad_table_is_an_error_naming_the_file(tmp_path: Path, text: str, why: str) -> None:
    path = tmp_path / "per_scene.csv"
    path.write_text(text)
    with pytest.raises(ValueError) as e:
        read_per_scene(path)
    assert str(e.value).startswith(f"{path}: ") and why in str(e.value)
    (tmp_path / "eval.json").write_text("[1]")
    with pytest.raises(ValueError, match="not an evaluate eval.json"):
        read_eval_json(path)
