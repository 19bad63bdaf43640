"""Run logging: TensorBoard scalars (x axis = env steps), a console progress bar, summary.json.

The python log file is Hydra's ``<run dir>/train.log``; this module adds the rest.
"""

from __future__ import annotations

import json
import logging
import os
import sys
from pathlib import Path
from typing import Any

from torch.utils.tensorboard import SummaryWriter
from tqdm import tqdm

log = logging.getLogger("drlzoo")


class RunLogger:
    """Writes the TensorBoard tags of DESIGN.md section 5 and drives the progress bar."""

    def __init__(
        self,
        run_dir: Path,
        total_steps: int,
        initial_step: int = 0,
        progress: bool = True,
        purge_step: int | None = None,
    ) -> None:
        """``purge_step``: on resume, TensorBoard discards points logged at steps >= it by
        the earlier process after its last checkpoint, so a curve continues instead of
        doubling back."""
        self.run_dir = run_dir
        self.writer = SummaryWriter(log_dir=str(run_dir), purge_step=purge_step)
        self.bar = tqdm(
            total=total_steps, initial=initial_step, unit="step", dynamic_ncols=True,
            disable=not progress, file=sys.stderr, smoothing=0.05,
        )
        self._postfix: dict[str, str] = {}

    def scalars(self, values: dict[str, float], step: int) -> None:
        for tag, value in values.items():
            self.writer.add_scalar(tag, value, step)

    def advance_to(self, step: int) -> None:
        self.bar.update(step - int(self.bar.n))

    def postfix(self, **values: float) -> None:
        self._postfix.update({k: f"{v:.1f}" for k, v in values.items()})
        self.bar.set_postfix(self._postfix, refresh=False)

    def close(self) -> None:
        self.bar.close()
        self.writer.flush()
        self.writer.close()


def write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    """Write JSON to a temp file, fsync, and rename over ``path``: readers never see half a file."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        json.dump(data, f, indent=2, allow_nan=False)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
