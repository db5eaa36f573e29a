"""README.md's section "Your own plant": its code block, extracted from the README and run as a
reader would paste it (a fresh Python process in an empty folder), is at most ten lines and
does what the section says: a safe learning loop whose history reads as described."""
import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"

CHECKS = """
assert isinstance(hist, cl.LearningHistory) and len(hist.episodes) == 3
assert min(hist.margins()) >= 0                              # safe on the true system
assert hist.final.sigma_eta == 0 and K.matrices()[3].shape == (2, 3)
b = hist.budgets()
assert (b[1:] <= b[:-1]).all() and b[-1, 3] < b[0, 3]       # budgets never grow; B was learnt
s = hist.suboptimality()
assert s[-1] < s[0]
assert abs(hist.safe_event_confidence - 0.85) < 1e-12      # the union bound the section quotes
print("README CHECKS PASSED")
"""


def snippet():
    """The first python block of the section '## Your own plant'."""
    text = README.read_text(encoding="utf-8")
    section = re.search(r"^## Your own plant\s*\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    assert section, "README.md has no section '## Your own plant'"
    blocks = re.findall(r"^```python\n(.*?)^```", section.group(1), re.S | re.M)
    assert blocks, "the section 'Your own plant' has no ```python block"
    return blocks[0]


def test_snippet_is_ten_lines():
    lines = [ln for ln in snippet().splitlines() if ln.strip()]
    assert len(lines) <= 10, f"{len(lines)} lines"
    assert "cl.safe_learning_loop(" in snippet() and "hist." in snippet()


def test_snippet_runs_as_pasted(tmp_path):
    proc = subprocess.run([sys.executable, "-c", snippet() + CHECKS], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout
    assert "README CHECKS PASSED" in out
    assert re.search(r"^\s*final\s+\d+", out, re.M), out       # the table it prints
    assert "eps_A_inf" in out and "margin" in out
