"""The README's first commands and its Python example stay true."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_readme_python_example_runs_and_shows_the_uncertain_model_error(capsys):
    code = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    printed = capsys.readouterr().out
    final = namespace["run"]["error"][-1]
    assert "final error (rad):" in printed  # a user running the example sees the result
    assert f"{np.round(final, 5)}" in printed
    scheme, logs = namespace["scheme"], namespace["logs"]
    assert "drake_robctl.schemes" in code
    plant = scheme.plant
    q = plant.GetPositions(plant.GetMyContextFromRoot(logs.context))
    q_final = np.array([0.2, 0.3, 0.1, 0.4, 0.25, 0.35])
    error = np.abs(q - q_final)
    assert error.max() < 5e-3          # tracks ...
    assert error[:3].max() > 1e-4      # ... with the residual error of the uncertain link 2


def test_ci_runs_the_readme_test_command():
    commands = [line for line in re.search(r"```\n(.*?)```", README, re.S).group(1).splitlines()
                if line.strip()]
    assert len(commands) == 2
    assert commands[1] in (ROOT / ".ci" / "run").read_text()
