"""``python -m cooptraj.export CKPT --out DIR``: a training checkpoint to an export folder."""

from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from ..train.checkpoint import CheckpointError
from .files import ExportError
from .writer import export_checkpoint

__all__ = ["main"]


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m cooptraj.export CKPT --out DIR``."""
    parser = argparse.ArgumentParser(
        prog="python -m cooptraj.export",
        description="Write a trained network as DIR/model.safetensors + DIR/model.json "
        "(docs/export-format.md) from a training checkpoint.",
    )
    parser.add_argument("checkpoint", metavar="CKPT", help="training checkpoint file")
    parser.add_argument("--out", metavar="DIR", required=True, help="export folder")
    args = parser.parse_args(argv)
    try:
        result = export_checkpoint(args.checkpoint, args.out)
    except (CheckpointError, ExportError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(f"wrote {result.weights} ({result.weights_bytes / 1e6:.1f} MB)")
    print(f"wrote {result.json}")
    print(f"parameters: {result.parameters:,}")
    return 0
