"""Text against output: the claims the notebooks' prose makes about numbers their cells print,
checked on the *executed* notebooks, in whichever mode they were executed (fast under
`make test`, paper scale after `make book`).

Each claim names a notebook, a sentence of its Markdown that makes the claim (so the check fails
if the prose changes without the check), the cell whose printed output it is about, a regular
expression that reads the numbers from that output, and the condition they must meet. The
executed copies come from ``CSLQR_NOTEBOOKS_EXECUTED`` (``make test`` points it at the copies
nbmake executed in fast mode; for paper scale point it at copies executed without
``CSLQR_FAST``, e.g. ``pytest --nbmake --overwrite`` on a copy of notebooks/, or at a paper-scale
book's ``_build/paper/jupyter_execute/notebooks`` right after the build executed them) or,
failing that, from the book's last build (``_build/jupyter_execute/``, which holds outputs only
for the notebooks that build executed); without outputs the tests skip. Wall-clock values are not asserted (they measure the machine,
not the text; docs/book_conventions.md asks prose to give no timing the cells do not print); a
timing claim is checked only as an order of magnitude between two things the same cell timed
on the same machine (notebook 10: a state-space step against an IPOPT solve, about 200x apart).

**Both scales.** A claim is checked on a copy executed at either scale unless its prose speaks of
one scale only (``scale="fast"`` or ``"paper"``: notebook 08's "In fast mode ..." and "At paper
scale ..." paragraphs); such a claim is checked only on a copy of its scale, which ``SCALES``
reads from the copy's own output (a copy whose scale cannot be read fails). Every fast-mode claim
has a paper-scale half on the same cell (``test_every_fast_claim_has_a_paper_half``), so a
paper-scale build checks what the prose says of it.
"""
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import pytest

REPO = Path(__file__).resolve().parents[1]
BOOK_EXECUTED = REPO / "_build" / "jupyter_execute" / "notebooks"


def executed_dir():
    env = os.environ.get("CSLQR_NOTEBOOKS_EXECUTED")
    if env:
        return Path(env) if Path(env).is_absolute() else REPO / env
    return BOOK_EXECUTED


@dataclass
class Claim:
    stem: str           # notebook
    prose: str          # a phrase of its Markdown that states the claim
    cell: str           # id of the cell whose output backs it
    pattern: str        # regex over that cell's printed text; groups are floats
    holds: Callable     # condition on the floats read
    what: str           # the claim, for the failure message
    doc: str = ""       # the page making the claim, when it is not the notebook (repo path)
    scale: str = "both"  # "fast" / "paper": the prose speaks of that scale only (SCALES)
    rows: bool = False  # holds gets the list of every match's values (tables, one row a match)


# How each notebook with a claim of one scale tells its scale: (cell, regex with one group,
# {value: scale}); the value read from the executed copy's output.
SCALES = {
    "08_safe_learning_loop": ("57b52f97", r"of (\d+) true systems", {"20": "fast", "100": "paper"}),
}


F = r"([-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)"


def _floats(text):
    """The numbers of a printed numpy array's body (``0.4   0.4   0.063``)."""
    return [float(v) for v in text.split()]


CLAIMS = [
    Claim("quickstart", "check the constraints", "aee88393",
          rf"largest \|x_1\| = {F}, \|x_2\| = {F} \(box 8\); largest \|u\| = {F}",
          lambda x1, x2, u: x1 <= 8 and x2 <= 8 and u <= 4, "the run stays in the boxes"),
    Claim("00_overview", "a lower bound for every constrained one", "2b6eb13d",
          rf"sqrt\(tr P\) = {F}; FIR nominal \(L = 15, x0 = 0\): {F}",
          lambda lqr, fir: lqr <= fir, "the LQR cost is below the constrained FIR cost"),
    Claim("01_sls_parametrisation", "compares the state with both expansions", "fb2e760c",
          rf"corrected \(power t-1\) {F}, printed \(power t\) {F}",
          lambda good, bad: good < 1e-12 and bad > 0.05, "erratum 8: only t-1 matches"),
    Claim("01_sls_parametrisation", "($2^{12} = 4096$ sequences)", "8c8c9ed3",
          rf"^(\d+) sequences", lambda n: n == 4096, "4096 sequences enumerated"),
    Claim("02_robust_constraint_tightening", "the optimised\n$(\\gamma, \\tau)$", "04bfc45d",
          rf"gamma = {F}, tau = {F}", lambda g, t: 0 < g < 1 and 0 < t < 1,
          "the design is feasible with gamma, tau < 1"),
    Claim("02_robust_constraint_tightening", "computes both series divisions", "0af2cdf1",
          rf"with I - Delta_hat {F}, with the printed I \+ Delta_hat {F}",
          lambda good, bad: good < 1e-10 and bad > 1e-2, "erratum 9: only I - Delta matches"),
    Claim("02_robust_constraint_tightening", "Past $\\varepsilon \\approx 0.08$", "5541c4e5",
          rf"infeasible beyond (?:eps = )?{F}", lambda e: 0.075 < e < 0.085,
          "(3.6) infeasible past eps of about 0.08"),
    Claim("03_fir_reduction", "the optimum keeps it at zero here", "7ac2bb2f",
          r"by L \{(.*?)\}", None, "the optimised tail is zero"),
    Claim("04_suboptimality_bounds", "the nominal FIR optimum at $L=15$ is 6 % above the LQR cost",
          "b16a69e8", rf"the nominal FIR optimum at L = 15 is {F} % above",
          lambda p: 5 <= p <= 7, "L = 15 costs about 6 %"),
    Claim("04_suboptimality_bounds", "applies only for $\\varepsilon\\lesssim 0.012$", "9943eb44",
          rf"Theorem 4.1 needs eps <= {F}", lambda e: 0.0115 <= e <= 0.0125,
          "Theorem 4.1 applies up to eps of about 0.012"),
    Claim("04_suboptimality_bounds", "(up to about 100)", "f124110e",
          r"actual suboptimality at L = 30: \[([^\]]*)\]", None, "the bound is loose by 5 to ~100"),
    Claim("04_suboptimality_bounds", "at $\\varepsilon=0.00025$ the bound is about 4 %", "f124110e",
          rf"actual {F} \(L = 15\) and {F} \(L = 30\); Theorem 4.1 gives {F} \(printed\)",
          lambda a15, a30, b: abs(b - 0.042) < 0.003 and a15 > b > a30,
          "the bound is about 4 %, L = 15 exceeds it, L = 30 does not"),
    Claim("05_estimation_theorem", "about a third of it", "58090278",
          rf"worst-case state use {F}, input use {F}", lambda s, u: 0.25 < max(s, u) < 0.4,
          "the worst case uses about a third of the box"),
    Claim("05_estimation_theorem", "the probabilities are at least 0.45\n(C.1) and 0.4 (C.2",
          "67c85b94", rf"smallest probability over \d+ draws: {F}", lambda p: p >= 0.4,
          "Proposition C.2's probabilities are at least 0.4"),
    Claim("05_estimation_theorem", "a few hundred thousand samples", "de7d4606",
          rf"condition \(5.4\): T >~ {F}", lambda T: 1e5 < T < 1e6,
          "Corollary 5.2 asks for a few hundred thousand samples"),
    Claim("05_estimation_theorem", "$M_T$ is infinite until (4.2) is feasible", "de7d4606",
          rf"T =\s+100000: eps = {F}, M_T = inf", lambda e: e > 0, "M_T is infinite at T = 1e5"),
    Claim("06_double_integrator_figures", "only about 0.95 on our estimate", "32aeadab",
          rf"on our estimate:\s+sound {F}, printed {F}", lambda s, p: s >= 1 and 0.94 < p < 0.96,
          "on the estimate: sound >= 1, printed about 0.95"),
    Claim("06_double_integrator_figures", "With the\nprinted bound it is at least one on the true system", "32aeadab",
          rf"on the true system: sound {F}, printed {F}", lambda s, p: s >= 1 and p >= 1,
          "on the true system both terms are at least 1"),
    Claim("07_additive_vs_system_response", "$0.1+0.02\\cdot8+0.02\\cdot4=0.34$", "a3d30ea7",
          rf"sigma_w~ = {F}", lambda s: abs(s - 0.34) < 1e-3, "sigma_w~ = 0.34"),
    # notebook 08: fast mode learns little; the prose says what each mode prints
    Claim("08_safe_learning_loop", "the cell prints that the certainty-equivalent controller is unsafe on a sizeable\nshare",
          "57b52f97", r"violated on (\d+) \(certainty equivalent\) and (\d+) \(robust\) of (\d+) true systems",
          lambda ce, rob, n: rob == 0 and ce >= 0.2 * n, "CE unsafe on a sizeable share, robust on none"),
    Claim("08_safe_learning_loop", "(by about 1 % of the bound", "57b52f97",
          rf"worst shares {F} and {F}", lambda ce, rob: 1.0 < ce < 1.02 and rob < 0.95,
          "the CE violation is about 1 %, the robust design keeps a margin"),
    Claim("08_safe_learning_loop", "(the cell prints it: not more than 5 points below the stated\n$95\\%$, on 807 trials)",
          "aa03fdeb", r"^T = (\d+): coverage [\d.]+ \((\d+)/(\d+)\) at stated 0.95: (passed)",
          lambda rows: set(rows) == {(100, rows[0][1], 807, "passed")}, "fast mode: the check at T = 100 passes on 807 trials",
          scale="fast", rows=True),
    Claim("08_safe_learning_loop", "($T=100$; at paper scale also $300$)",
          "aa03fdeb", r"^T = (\d+): coverage [\d.]+ \((\d+)/(\d+)\) at stated 0.95: (passed)",
          lambda rows: {(T, n, ok) for T, _, n, ok in rows} == {(100, 807, "passed"), (300, 807, "passed")},
          "paper scale: the checks at T = 100 and 300 pass on 807 trials each", scale="paper", rows=True),
    Claim("08_safe_learning_loop", "shrinks at Theorem 5.1's\n$T^{-1/2}$ rate", "aa03fdeb",
          rf"median bound slope {F}", lambda s: -0.6 <= s <= -0.4, "the bound shrinks like T^-1/2"),
    Claim("08_safe_learning_loop", "only after a few thousand\ntransitions, the one on $A$", "aa03fdeb",
          r"'eps_B_2': (\d+), 'eps_A_inf': (\d+), 'eps_B_inf': (\d+)",
          lambda b2, a_inf, b_inf: 1000 <= b_inf <= 5000 and 5000 <= a_inf <= 20000,
          "B reaches the prior after a few thousand transitions, A after about ten thousand"),
    # the double integrator's loop, one row of one.table() a match: (data, eps_A_inf, eps_B_inf, action)
    Claim("08_safe_learning_loop", "so the table says \"kept the previous controller\" for the middle episodes, the budget on\n$A$ stays at the prior and only the final design uses a smaller budget on $B$",
          "70f780dd", rf"^\s*(?:\d+|final)\s+(\d+)\s+{F}\s+{F}\s.*?(designed|kept)",
          lambda rows: (len(rows) == 5 and rows[-1][0] == 4500 and all(abs(a - 0.03) < 5e-5 for _, a, _, _ in rows)
                        and all(abs(b - 0.03) < 5e-5 for _, _, b, _ in rows[:-1]) and rows[-1][2] < 0.03
                        and all(act == "kept" for *_, act in rows[1:-1])),
          "fast mode: the middle episodes kept, A at the prior, B smaller only at the final design",
          scale="fast", rows=True),
    Claim("08_safe_learning_loop", "the budget on $B$ drops below\n  the prior after a few thousand transitions, the one on $A$ only in the last episodes",
          "70f780dd", rf"^\s*(?:\d+|final)\s+(\d+)\s+{F}\s+{F}\s.*?(designed|kept)",
          lambda rows: (len(rows) == 6 and rows[-1][0] == 15500
                        and 1000 <= next((d for d, _, b, _ in rows if b < 0.03 - 5e-5), 0) <= 7500
                        and next((i for i, (_, a, _, _) in enumerate(rows) if a < 0.03 - 5e-5), -1) >= 4),
          "paper scale: B below the prior after a few thousand transitions, A only in the last episodes",
          scale="paper", rows=True),
    Claim("08_safe_learning_loop", "the cell above prints the\n  smallest margin", "3fe50a6d",
          rf"smallest exact worst-case margin over all trials and designs: {F}", lambda m: m > 0.5,
          "the exact worst-case margin stays far above zero"),
    Claim("08_safe_learning_loop", "(the learning\n  controllers use about a fifth of the boxes in the worst case", "3fe50a6d",
          rf"smallest exact worst-case margin over all trials and designs: {F}", lambda m: 0.7 <= m <= 0.9,
          "paper scale: the worst case uses about a fifth of the boxes", scale="paper"),
    Claim("08_safe_learning_loop", "final unexcited controller's actual suboptimality is a small fraction of the\n  first episode's",
          "3fe50a6d", r"median actual suboptimality per design: \[([^\]]*)\]",
          lambda sub: _floats(sub)[-1] < 0.25 * _floats(sub)[0],
          "paper scale: the final design's suboptimality is a small fraction of the first's", scale="paper"),
    Claim("08_safe_learning_loop", "$J$, which stays 6-7 % above $J_\\star$ (the FIR length $L=15$ and robustness; both modes print it)",
          "3fe50a6d", r"median controller-only suboptimality: \[([^\]]*)\]",
          lambda own: all(0.055 <= v <= 0.075 for v in _floats(own)),
          "the controller's own cost stays 6-7 % above J* in both modes"),
    Claim("08_safe_learning_loop", "(0.80 for\n  the four episodes of fast mode", "1c4db2ce",
          rf"offered: (\d+) at confidence 0.95[\s\S]*hold\) >= about {F}",
          lambda e, p: (e, p) == (4, 0.80), "fast mode: the union bound 0.80 for four episodes", scale="fast"),
    Claim("08_safe_learning_loop", "0.75 for the five at paper scale)", "1c4db2ce",
          rf"offered: (\d+) at confidence 0.95[\s\S]*hold\) >= about {F}",
          lambda e, p: (e, p) == (5, 0.75), "paper scale: the union bound 0.75 for five episodes", scale="paper"),
    Claim("08_safe_learning_loop", "the final controller pays about $1.2\\,J_\\star$", "96618e92",
          rf"^ final\s+\d+(?:\s+{F}){{6}}",
          lambda sub: 0.1 < sub < 0.3, "the 3-state plant's final design pays about 1.2 J*"),
    Claim("08_safe_learning_loop", "falls to a fraction of the prior within the first few\nthousand transitions (in both modes)",
          "96618e92", rf"median budgets of the final design: \[{F}\s+{F}\s+{F}\s+{F}\]",
          lambda a2, b2, ai, bi: bi < 0.5 * 0.02, "the 3-state plant learns B to under half the prior"),
    Claim("08_safe_learning_loop", "the cell prints $\\sigma_\\eta$ rising from\nabout 0.28 to about 0.55", "c9a1e019",
          rf"auto\s+: final median eps_A_inf / prior {F}, eps_B_inf / prior {F}; sigma_eta per episode \[\s*{F}\s+{F}\s+{F}\s*\]",
          lambda a, b, s0, s1, s2: 0.25 < s0 < 0.32 and 0.48 < s2 < 0.6 and s0 < s1 < s2 and a < 0.7,
          "automatic excitation rises from about 0.28 to about 0.55 and learns A"),
    Claim("08_safe_learning_loop", "excitation leaves it at 0.7-0.8 of it", "c9a1e019",
          rf"fixed 0.2: final median eps_A_inf / prior {F}", lambda a: 0.65 <= a <= 0.85,
          "fixed excitation leaves eps_A at 0.7-0.8 of the prior"),
    # notebook 10: what its tables print in both modes ((?:\s+F){6}: a repeated group keeps its
    # last capture, here the 6th column, the online median)
    Claim("10_against_robust_mpc", "In both modes the SLS row's two\n*unsafe* columns are 0", "dfaca5d1",
          rf"^SLS \(3\.6\)\s+{F}\s+{F}\s+{F}", lambda rows: all(uni == 0 == greedy for _, uni, greedy in rows),
          "Theorem 3.1: the SLS controller is never unsafe, on any plant's table", rows=True),
    Claim("10_against_robust_mpc", "faster than every MPC's by more than an order of magnitude", "dfaca5d1",
          rf"^SLS \(3\.6\)(?:\s+{F}){{6}}[\s\S]*?^certainty-equivalent MPC(?:\s+{F}){{6}}"
          rf"[\s\S]*?^multi-stage MPC \(\d+ scenarios\)(?:\s+{F}){{6}}[\s\S]*?^tube MPC \(folded\)(?:\s+{F}){{6}}",
          lambda rows: all(10 * sls < t for sls, *mpcs in rows for t in mpcs),
          "the SLS online step is more than ten times faster than every MPC's, on every plant", rows=True),
    Claim("10_against_robust_mpc", "no method left the constraints on any sampled\nboundary system", "d7a39c4d",
          r"^\w+ at eps = (?:[^\n]*?(left the constraints or stopped on sampled true systems: none of the methods)|[^\n]*)",
          lambda rows: all(found for found, in rows), "no method left the constraints on any plant's sampled systems",
          rows=True),
    # claims of the reference pages about what notebook 06 prints
    Claim("06_double_integrator_figures", "$M_\\zeta$ is 0 up to $\\varepsilon$ of about 0.033 and infinite "
          "beyond (the paper: between 0.03 and 0.05); with the sound bound the transition moves to "
          "about 0.027", "df1a9b90",
          rf"printed : M finite \(and ~0\) up to eps = {F}, infinite beyond\nsound\s+: M finite "
          rf"\(and ~0\) up to eps = {F}", lambda p, s: abs(p - 0.033) < 1e-3 and abs(s - 0.027) < 1e-3,
          "Figure 2c's transitions at about 0.033 and 0.027", doc="docs/errata.md"),
    Claim("06_double_integrator_figures", "dips just below 1 (about 0.95", "32aeadab",
          rf"on our estimate:\s+sound {F}, printed {F}", lambda s, p: s >= 1 and 0.94 < p < 0.96,
          "the printed term on the estimate is about 0.95", doc="docs/errata.md"),
    Claim("06_double_integrator_figures", "| on the true system | 1.417 | 1.200 |", "32aeadab",
          rf"on the true system: sound {F}, printed {F}",
          lambda s, p: abs(s - 1.417) < 5e-4 and abs(p - 1.2) < 5e-4,
          "REPRODUCTION's table of the smallest tau", doc="REPRODUCTION.md"),
    # the bracketing search's own tolerance is 1e-5 (REPRODUCTION.md): the claim holds to it
    Claim("06_double_integrator_figures", "**0.00825** with the sound bound, 0.01086 with the printed one",
          "32aeadab", rf"largest feasible eps \(sigma_eta = 0.5, x0 = 0\): sound {F}, printed {F}",
          lambda s, p: abs(s - 0.00825) <= 1e-5 and abs(p - 0.01086) <= 1e-5,
          "REPRODUCTION's largest feasible eps of Figure 1a", doc="REPRODUCTION.md"),
]


def _special(claim, text):
    """The two claims whose output is a list."""
    if claim.cell == "7ac2bb2f":
        tails = [float(v) for v in re.findall(r"'([^']+)'", text)]
        return bool(tails) and max(tails) < 1e-6
    ratios = [float(v) for v in text.split()]
    return len(ratios) >= 3 and min(ratios) >= 5 and max(ratios) <= 200


def _words(text):
    return " ".join(text.split())


def _notebook(stem):
    path = executed_dir() / f"{stem}.ipynb"
    if not path.is_file():
        pytest.skip(f"no executed copy of {stem} in {executed_dir()} (run make test or make book)")
    nb = json.loads(path.read_text(encoding="utf-8"))
    if not any(c.get("outputs") for c in nb["cells"] if c["cell_type"] == "code"):
        # myst-nb writes outputs into _build/jupyter_execute only when it executed the notebook
        # in that build (a cache hit renders them without writing them there)
        pytest.skip(f"{path} holds no outputs; point CSLQR_NOTEBOOKS_EXECUTED at executed copies")
    return nb


def _printed(cell):
    parts = []
    for o in cell.get("outputs", []):
        if o.get("output_type") == "stream":
            parts.append("".join(o.get("text", "")))
        elif o.get("output_type") == "error":
            parts.append(f"ERROR {o.get('ename')}: {o.get('evalue')}")
    return "".join(parts)


def _value(text):
    """A group as read: a float where it is a number, else the string (or None)."""
    try:
        return float(text)
    except (TypeError, ValueError):
        return text


def scale_of(stem, nb):
    """``"fast"`` or ``"paper"``: the scale ``nb`` was executed at, read from its output
    (``SCALES``); fails when the output says neither."""
    assert stem in SCALES, f"{stem}: a claim of one scale needs an entry in SCALES"
    cell_id, pattern, scales = SCALES[stem]
    cell = next((c for c in nb["cells"] if c.get("id") == cell_id), None)
    assert cell is not None, f"{stem}: no cell {cell_id} (SCALES)"
    m = re.search(pattern, _printed(cell), re.M)
    assert m and m[1] in scales, \
        f"{stem} cell {cell_id}: cannot tell the scale, {pattern!r} reads {m and m[1]!r} (SCALES: {scales})"
    return scales[m[1]]


@pytest.mark.parametrize("claim", CLAIMS, ids=lambda c: f"{c.stem[:2]}-{c.cell}-{c.scale[0]}-{c.what[:30]}")
def test_prose_agrees_with_the_output(claim):
    nb = _notebook(claim.stem)
    if claim.scale != "both" and scale_of(claim.stem, nb) != claim.scale:
        pytest.skip(f"a {claim.scale}-scale claim; {claim.stem} was executed at the other scale")
    if claim.doc:
        prose = (REPO / claim.doc).read_text(encoding="utf-8")
    else:
        prose = "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")
    assert _words(claim.prose) in _words(prose), \
        f"{claim.doc or claim.stem}: the prose no longer says {claim.prose!r}; update the claim"
    cell = next((c for c in nb["cells"] if c.get("id") == claim.cell), None)
    assert cell is not None, f"{claim.stem}: no cell {claim.cell}"
    text = _printed(cell)
    m = re.search(claim.pattern, text, re.M)
    assert m, f"{claim.stem} cell {claim.cell}: output {text[:300]!r} does not match {claim.pattern!r}"
    if claim.rows:
        found = list(re.finditer(claim.pattern, text, re.M))
        ok, said = claim.holds([tuple(map(_value, r.groups())) for r in found]), [r[0] for r in found]
    else:
        ok = _special(claim, m[1]) if claim.holds is None else claim.holds(*map(_value, m.groups()))
        said = m[0]
    assert ok, f"{claim.stem}: the prose says {claim.what}, the output says {said!r}"


def test_every_fast_claim_has_a_paper_half():
    """A claim of fast mode only has a paper-scale claim on the same cell (what the prose says the
    paper-scale run prints), and a notebook with claims of one scale can tell its scale."""
    for claim in CLAIMS:
        assert claim.scale in ("both", "fast", "paper"), f"{claim.what}: scale {claim.scale!r}"
        if claim.scale != "both":
            assert claim.stem in SCALES, f"{claim.stem}: its {claim.scale}-scale claims need SCALES"
        if claim.scale == "fast":
            assert any(c.scale == "paper" and (c.stem, c.cell) == (claim.stem, claim.cell) for c in CLAIMS), \
                f"{claim.stem} cell {claim.cell}: the fast-mode claim {claim.what!r} has no paper-scale half"


BOOK_STEMS = ["quickstart", "00_overview", "01_sls_parametrisation",
              "02_robust_constraint_tightening", "03_fir_reduction", "04_suboptimality_bounds",
              "05_estimation_theorem", "06_double_integrator_figures",
              "07_additive_vs_system_response", "08_safe_learning_loop", "09_your_own_plant",
              "10_against_robust_mpc"]


@pytest.mark.parametrize("stem", BOOK_STEMS)
def test_outputs_print_clean_numbers(stem):
    """No numpy scalar reprs (``np.float64(0.5)``) and no error in a printed output."""
    nb = _notebook(stem)
    for c in nb["cells"]:
        if c["cell_type"] != "code":
            continue
        text = _printed(c)
        assert "np.float64(" not in text and "np.int64(" not in text, \
            f"{stem} cell {c['id']}: a raw numpy scalar in {text[:200]!r}"
        assert not text.startswith("ERROR") and "\nERROR " not in text, f"{stem}: {text[:300]}"
