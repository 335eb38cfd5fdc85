"""examples/*.py run and say what they should: solve_qp's x meets its constraints (checked here
from the printed x), your_task completes, paper_fig3 writes a PNG of the five schemes."""
import os
import re
import subprocess
import sys

import numpy as np

from conftest import SOURCE_DIR

EXAMPLES = os.path.join(SOURCE_DIR, "examples")


def run(name, *args, cwd=None):
    p = subprocess.run([sys.executable, os.path.join(EXAMPLES, name), *args], capture_output=True,
                       text=True, timeout=300, cwd=cwd)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_solve_qp_example():
    out = run("solve_qp.py")
    assert out.startswith("status=solved")
    x = np.array([float(v) for v in re.search(r"x=\[([^\]]*)\]", out).group(1).split()])
    assert abs(x.sum() - 1.0) < 1e-5 and np.all(x >= -0.2 - 1e-9) and np.all(x <= 0.8 + 1e-9)


def test_your_task_example():
    out = run("your_task.py")
    assert "completed=True" in out and "ticks=3500" in out


def test_paper_fig3_example(tmp_path):
    out = run("paper_fig3.py", "--out", str(tmp_path / "fig3.png"))
    assert "wrote" in out
    with open(tmp_path / "fig3.png", "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    assert os.path.getsize(tmp_path / "fig3.png") > 50_000
