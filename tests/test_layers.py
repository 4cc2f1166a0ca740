"""The package keeps its layer order (tests/layers.py): no upward import, no cycle."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import layers

PACKAGE = Path(__file__).resolve().parents[1] / "drake_robctl"


def test_no_import_goes_up_a_layer_and_no_cycle():
    problems = layers.violations(PACKAGE)
    assert not problems, "\n".join(problems)


def test_every_module_is_in_a_layer():
    for path in PACKAGE.rglob("*.py"):
        layers.layer_of(layers._module_name(PACKAGE, path))


def _tree(tmp_path, files: dict[str, str]) -> Path:
    root = tmp_path / "drake_robctl"
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))
    return root


def test_checker_catches_a_planted_upward_import_lazy_or_not(tmp_path):
    root = _tree(tmp_path, {
        "__init__.py": "",
        "plants/__init__.py": "",
        "plants/robot.py": "def f():\n    from drake_robctl.controllers import pd\n",
        "controllers/__init__.py": "",
        "controllers/pd.py": "from ..plants import robot\n",
        "schemes/__init__.py": "",
        "schemes/loop.py": "import importlib\nimportlib.import_module('drake_robctl.experiments.x')\n",
        "experiments/__init__.py": "",
        "experiments/x.py": "",
    })
    problems = layers.violations(root)
    assert any("drake_robctl.plants.robot:2 imports drake_robctl.controllers" in p for p in problems)
    assert any("drake_robctl.schemes.loop:2 imports drake_robctl.experiments.x" in p for p in problems)
    assert any(p.startswith("import cycle") for p in problems)
    assert not any(p.startswith("drake_robctl.controllers.pd") for p in problems)  # downward is fine


def test_checker_catches_siblings_importing_each_other(tmp_path):
    root = _tree(tmp_path, {
        "__init__.py": "",
        "controllers/__init__.py": "",
        "controllers/a.py": "from drake_robctl.observers.b import B\n",
        "observers/__init__.py": "",
        "observers/b.py": "B = 1\n",
    })
    assert any("siblings" in p for p in layers.violations(root))


def test_light_imports():
    """``import drake_robctl.controllers`` / ``.schemes`` pull in neither scipy.signal nor
    matplotlib (a fresh interpreter, so that no other test's imports count)."""
    code = ("import sys, drake_robctl.controllers, drake_robctl.schemes; "
            "print(sorted(m for m in ('scipy.signal', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
