"""The trainer: CoopTrajNet with the paper's scheme (SPEC 5), on one process or DDP, resumable.

``python -m cooptraj.train`` (:mod:`.cli`: the arguments and every check before training) runs
the loop of :mod:`.loop` (Adam + OneCycle on the loss of :mod:`.loss`, bit-exact resumption)
over the scenes and epoch plan of :mod:`.data`, validates with :mod:`.validation`, logs with
:mod:`.log`, saves :mod:`.checkpoint` files and spreads over ranks with :mod:`.ddp`.
"""

from .cli import DEFAULTS, TrainSetupError, main, parse_args, prepare, run

__all__ = ["DEFAULTS", "TrainSetupError", "main", "parse_args", "prepare", "run"]
