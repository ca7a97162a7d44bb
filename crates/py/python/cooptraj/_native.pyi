"""Type stubs of the native module (checked against the built module by tests/test_stubs.py)."""

from typing import Any, Dict, List, Optional, Sequence

__version__: str

class Dataset:
    """The scenes of ``scene_dir`` with the maps of ``map_dir`` (``cooptraj.ArgoverseDataset``
    wraps it)."""

    epoch: int
    def __init__(
        self,
        scene_dir: str,
        map_dir: str,
        mode: str,
        seed: int,
        theta_gt: Optional[float],
        theta_type: Optional[float],
        theta_aoi: bool,
        beta: Optional[float],
    ) -> None:
        """``mode`` is ``"train"`` or ``"eval"``. ``theta_gt`` and ``theta_type`` lie in [0, 1],
        ``beta`` in [0, 4]; a value outside raises ``ArgumentError`` naming the argument. ``None``
        means drawn per sample in training (thetas ~ U[0, 1], beta ~ U[0, 2) per cooperative
        actor) and theta 0, beta 1 in evaluation. A transmitted path keeps at most its first 256
        points (512 m). Scene CSV ``X``/``Y`` and map node ``x``/``y`` must have an absolute value
        of at most 1e7 m; a larger one is an error naming the file and line."""
    def __len__(self) -> int: ...
    def load_maps(self) -> None: ...
    def scene_paths(self) -> List[str]: ...
    def get(self, index: int) -> Dict[str, Any]: ...
    def batch(self, indices: Sequence[int], threads: int) -> Dict[str, Any]: ...

def collate(samples: Sequence[Dict[str, Any]]) -> Dict[str, Any]: ...
def synth(out: str, scenes: int, seed: int) -> int:
    """Writes ``scenes`` synthetic scenes of ``seed`` (``forecasting/*.csv`` + ``map_files/``)
    into ``out``, in place (not atomic as a whole); returns the number written."""

def _panic_for_tests() -> None: ...
