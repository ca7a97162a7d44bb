"""Type stubs of the native module (checked against the built module by tests/test_stubs.py)."""

from typing import Any, Dict, List, Optional, Sequence

__version__: str

class Dataset:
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
    ) -> None: ...
    def __len__(self) -> int: ...
    def load_maps(self) -> None: ...
    def scene_paths(self) -> List[str]: ...
    def get(self, index: int) -> Dict[str, Any]: ...
    def batch(self, indices: Sequence[int], threads: int) -> Dict[str, Any]: ...

def collate(samples: Sequence[Dict[str, Any]]) -> Dict[str, Any]: ...
def synth(out: str, scenes: int, seed: int) -> int: ...
