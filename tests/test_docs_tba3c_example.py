"""docs/torchrl_losses.md's TBA3CLoss example runs as written."""

from __future__ import annotations

import re
from pathlib import Path

PAGE = Path(__file__).resolve().parents[1] / "docs" / "torchrl_losses.md"


def test_readme_tba3c_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", PAGE.read_text(), flags=re.S)
    (example,) = [b for b in blocks if "TBA3CLoss" in b]
    scope: dict = {}
    exec(compile(example, str(PAGE), "exec"), scope)
    out = scope["out"]
    assert set(out.keys()) >= {"loss_objective", "loss_critic", "loss_entropy", "entropy"}
    assert all(v.isfinite() for v in out.values())
