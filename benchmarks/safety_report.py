"""Summaries of a safety run (:mod:`cslqr_lib.analysis.safety`): per plant and overall, the
systems checked, how many were on the boundary of the budget, unstable, unsafe (margin below 0)
or refuted the certificate by simulation, the smallest normalised margin (overall, states,
inputs), the largest gap between the certificate and the simulated worst case, and the
settings skipped as infeasible or unsolved.
"""
from dataclasses import dataclass, field

import numpy as np

from cslqr_lib.validation import check_type
from cslqr_lib.analysis.safety import SettingResult


@dataclass
class SafetyCounts:
    """The figures of one group of settings (a plant, or all).

    Attributes
    ----------
    settings : int
        Settings in the group.
    checked : int
        Settings synthesised and checked.
    infeasible : int
        Settings skipped: (3.6) infeasible.
    failed : int
        Settings skipped: no solver certified an answer.
    systems : int
        True systems checked.
    in_budget : int
        Of them, errors inside the budget (must be all).
    on_boundary : int
        Errors with both matrices at their bounds.
    full_A : int
        Errors with every row of ``Delta_A`` at its inf-bound and ``||Delta_A||_2`` at its bound.
    full_B : int
        The same for ``Delta_B`` (impossible for some shapes: :mod:`.boundary`).
    unstable : int
        True closed loops not stable.
    unsafe : int
        Unstable or a negative margin.
    refuted : int
        Simulations above the certificate.
    margin : float
        Smallest normalised margin ``1 - max(ratio_x, ratio_u)`` (``inf`` when none checked).
    margin_x : float
        Smallest state margin ``1 - ratio_x``.
    margin_u : float
        Smallest input margin ``1 - ratio_u``.
    worst : str
        The setting (label) and family of the smallest margin.
    gap : float
        Largest ``certificate - attained`` (the certificate over what the simulation reached).
    seconds : float
        Synthesis plus check time summed over the group's tasks.
    """

    settings: int = 0
    checked: int = 0
    infeasible: int = 0
    failed: int = 0
    systems: int = 0
    in_budget: int = 0
    on_boundary: int = 0
    full_A: int = 0
    full_B: int = 0
    unstable: int = 0
    unsafe: int = 0
    refuted: int = 0
    margin: float = float("inf")
    margin_x: float = float("inf")
    margin_u: float = float("inf")
    worst: str = ""
    gap: float = 0.0
    seconds: float = 0.0

    def add(self, result):
        """Add one setting's result to the counts.

        Parameters
        ----------
        result : SettingResult
            From :func:`cslqr_lib.analysis.safety.check_setting`.

        Raises
        ------
        TypeError
            When ``result`` is not a SettingResult.
        """
        check_type(result, "result", SettingResult)
        self.settings += 1
        self.seconds += result.synth_seconds + result.check_seconds
        if result.status == "infeasible":
            self.infeasible += 1
            return
        if result.status != "ok":
            self.failed += 1
            return
        c = result.check
        self.checked += 1
        self.systems += len(c.family)
        self.in_budget += int(c.flags["in_budget"].sum())
        self.on_boundary += int(c.flags["on_boundary"].sum())
        self.full_A += int((c.flags["A_every_row"] & c.flags["A_both"]).sum())
        self.full_B += int((c.flags["B_every_row"] & c.flags["B_both"]).sum())
        self.unstable += int((~c.stable).sum())
        self.unsafe += int(c.unsafe.sum())
        self.refuted += int(c.refuted.sum())
        i = int(np.argmin(c.margin))
        if c.margin[i] < self.margin:
            self.margin = float(c.margin[i])
            self.worst = f"{result.setting.label}, {c.family[i]} error"
        self.margin_x = min(self.margin_x, float(np.min(1 - c.ratio_x)))
        self.margin_u = min(self.margin_u, float(np.min(1 - c.ratio_u)))
        cert = np.maximum(c.ratio_x, c.ratio_u)
        gaps = (cert - c.attained)[c.stable]
        if gaps.size:
            self.gap = max(self.gap, float(np.max(gaps)))


@dataclass
class SafetySummary:
    """Counts per plant and overall.

    Attributes
    ----------
    plants : dict of str to SafetyCounts
        Per plant, in the order first seen.
    total : SafetyCounts
        Over every setting.
    skipped : list of str
        ``"label: reason"`` of every skipped setting.
    """

    plants: dict = field(default_factory=dict)
    total: SafetyCounts = field(default_factory=SafetyCounts)
    skipped: list = field(default_factory=list)

    def table(self, wall_seconds=None):
        """The summary as a plain-text table.

        Parameters
        ----------
        wall_seconds : float or None
            Wall time of the run, printed when given.

        Returns
        -------
        str
        """
        head = (f"{'plant':18s} {'settings':>8s} {'skip':>4s} {'systems':>7s} {'boundary':>8s} "
                f"{'full A':>6s} {'full B':>6s} {'unstable':>8s} {'unsafe':>6s} {'refuted':>7s} "
                f"{'margin':>7s} {'(x)':>7s} {'(u)':>7s} {'gap':>8s} {'cpu s':>7s}")
        lines = [head, "-" * len(head)]
        for name, c in list(self.plants.items()) + [("all", self.total)]:
            if name == "all":
                lines.append("-" * len(head))
            lines.append(
                f"{name:18s} {c.settings:8d} {c.infeasible + c.failed:4d} {c.systems:7d} "
                f"{_pct(c.on_boundary, c.systems):>8s} {_pct(c.full_A, c.systems):>6s} "
                f"{_pct(c.full_B, c.systems):>6s} "
                f"{c.unstable:8d} {c.unsafe:6d} {c.refuted:7d} {c.margin:7.4f} "
                f"{c.margin_x:7.4f} {c.margin_u:7.4f} {c.gap:8.1e} {c.seconds:7.0f}")
        t = self.total
        lines.append("")
        lines.append(f"systems checked {t.systems}, unsafe {t.unsafe}, unstable {t.unstable}, "
                     f"refuted by simulation {t.refuted}, outside the budget "
                     f"{t.systems - t.in_budget}; smallest normalised margin {t.margin:.4f} "
                     f"({t.worst})")
        lines.append(f"settings {t.settings}: checked {t.checked}, skipped {t.infeasible} "
                     f"infeasible and {t.failed} unsolved")
        if wall_seconds is not None:
            lines.append(f"wall time {wall_seconds:.0f} s ({wall_seconds / 60:.1f} min)")
        return "\n".join(lines)


    def markdown(self):
        """The per-plant figures as a Markdown table (for the README).

        Returns
        -------
        str
        """
        lines = ["| plant | settings (skipped) | true systems | on the boundary | unsafe | "
                 "smallest margin (states / inputs) |", "|---|---|---|---|---|---|"]
        for name, c in list(self.plants.items()) + [("**all**", self.total)]:
            lines.append(f"| {name} | {c.settings} ({c.infeasible + c.failed}) | {c.systems} | "
                         f"{_pct(c.on_boundary, c.systems)} | {c.unsafe} | {c.margin:.4f} "
                         f"({c.margin_x:.4f} / {c.margin_u:.4f}) |")
        return "\n".join(lines)


def _pct(k, n):
    return f"{100.0 * k / n:.0f}%" if n else "-"


def summarise(results):
    """Group results by plant (module docstring).

    Parameters
    ----------
    results : list of SettingResult
        From :func:`cslqr_lib.analysis.safety.run`.

    Returns
    -------
    SafetySummary
    """
    out = SafetySummary()
    for r in results:
        out.plants.setdefault(r.setting.plant, SafetyCounts()).add(r)
        out.total.add(r)
        if r.status != "ok":
            out.skipped.append(f"{r.setting.label}: {r.status} ({r.message})")
    return out
