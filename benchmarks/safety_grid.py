"""The plants and settings of the safety benchmark (``benchmarks/safety.py``) and of its fast
test: one list, so both run the same code on the same kind of settings.

Plants (Q = I, R = I, ``sigma_w = 0.1``, L = 15):

* the double integrator of Section 6 (:mod:`cslqr_lib.model.section6`);
* the 3-state, 2-input plant of the tests (``PLANT3_A``, ``PLANT3_B``, lightly unstable);
* :func:`cslqr_lib.model.plants.random_plant` ``(3, 1)`` seed 2, ``(4, 2)`` seed 0 and
  ``(4, 4)`` seed 3.

Per plant, ``eps`` in ``EPS`` and constraint cases ``(r_x, r_u, x0 radius)``: the wide boxes of
Section 6 (``|x| <= 8``, ``|u| <= 4``) from rest and from ``x0`` displaced to ``||x0||_inf`` of 2
and 3 (where the input at ``k = 0`` binds), and a tight state box (``|x| <= 2``, ``|u| <= 2``;
``0.5`` for the well-actuated 4x4 plant) from rest and displaced (where the state constraint
binds at ``k >= 1``). ``x0`` points along a fixed random direction per plant. Each case is run
with the robust controller (3.6) and the learning controller (``sigma_eta = SIGMA_ETA``) on the
same estimate and the same true systems (the seed does not depend on the kind). Settings that
turn out infeasible are part of the grid: the report counts them.
"""
import numpy as np

from cslqr_lib.model import section6
from cslqr_lib.model.plants import random_plant
from cslqr_lib.validation import as_positive_int
from cslqr_lib.analysis.safety import SafetySetting

PLANT3_A = np.array([[1.01, 0.1, 0.0], [0.0, 0.98, 0.1], [0.05, 0.0, 0.95]])
PLANT3_B = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]])
EPS = (0.002, 0.005, 0.01)
SIGMA_ETA = 0.1
WIDE = ((8.0, 4.0, 0.0), (8.0, 4.0, 2.0), (8.0, 4.0, 3.0))
TIGHT = ((2.0, 2.0, 0.0), (2.0, 2.0, 1.0))
TIGHT_4X4 = ((0.5, 2.0, 0.0), (0.5, 2.0, 0.25))


def plants():
    """The benchmark's plants (module docstring).

    Returns
    -------
    dict of str to (numpy.ndarray, numpy.ndarray, tuple)
        Name to ``(A, B, cases)``, ``cases`` a tuple of ``(r_x, r_u, x0 radius)``.
    """
    di = section6.true_system()
    r31, r42, r44 = random_plant(3, 1, 2), random_plant(4, 2, 0), random_plant(4, 4, 3)
    return {
        "double integrator": (di.A, di.B, WIDE + TIGHT),
        "plant3 (tests)": (PLANT3_A, PLANT3_B, WIDE + TIGHT),
        "random 3x1": (r31.A, r31.B, WIDE + TIGHT),
        "random 4x2": (r42.A, r42.B, WIDE + TIGHT),
        "random 4x4": (r44.A, r44.B, WIDE + TIGHT_4X4),
    }


def direction(index, n):
    """The fixed direction of ``x0`` for the plant at ``index``: ``||.||_inf = 1``.

    Parameters
    ----------
    index : int
        The plant's position in :func:`plants`.
    n : int
        States.

    Returns
    -------
    numpy.ndarray, shape (n,)
    """
    v = np.random.default_rng([100, index]).uniform(-1.0, 1.0, n)
    return v / np.abs(v).max()


def settings(n_systems, names=None, eps=EPS, cases=None, kinds=("robust", "learning")):
    """The grid of :class:`SafetySetting` (module docstring).

    Parameters
    ----------
    n_systems : int
        True systems per setting.
    names : list of str or None
        Plants to include (default all of :func:`plants`).
    eps : tuple of float
        Budgets.
    cases : list of int or None
        Positions in each plant's case list to include (default all).
    kinds : tuple of str
        ``"robust"`` and/or ``"learning"``.

    Returns
    -------
    list of SafetySetting
        Ordered by plant, eps, case, kind.

    Raises
    ------
    ValueError
        For an unknown plant name or kind.
    """
    n_systems = as_positive_int(n_systems, "n_systems")
    table = plants()
    names = list(table) if names is None else list(names)
    unknown = [n for n in names if n not in table]
    if unknown:
        raise ValueError(f"names = {unknown}: unknown plants; choose among {list(table)}")
    bad = [k for k in kinds if k not in ("robust", "learning")]
    if bad:
        raise ValueError(f"kinds = {bad}: give 'robust' and/or 'learning'")
    out = []
    for i, name in enumerate(table):
        if name not in names:
            continue
        A, B, plant_cases = table[name]
        x_dir = direction(i, A.shape[0])
        chosen = range(len(plant_cases)) if cases is None else cases
        for e in eps:
            for c_i in chosen:
                r_x, r_u, radius = plant_cases[c_i]
                for kind in kinds:
                    out.append(SafetySetting(
                        plant=name, A=A, B=B, r_x=r_x, r_u=r_u, x0=tuple(radius * x_dir + 0.0),
                        eps=float(e), sigma_eta=SIGMA_ETA if kind == "learning" else 0.0,
                        n_systems=n_systems, seed=100000 * i + 100 * round(1e4 * e) + c_i,
                        sigma_w=section6.SIGMA_W, L=section6.L))
    return out


PAPER_SYSTEMS = 100          # per setting: 108 of the 150 settings are feasible, 10,800 systems
FAST_SYSTEMS = 30
FAST = dict(names=("double integrator", "plant3 (tests)", "random 4x2"), eps=(0.005,),
            cases=(1, 3))


def paper_settings(n_systems=PAPER_SYSTEMS):
    """Every plant, eps and case, both kinds: the paper-scale grid.

    Parameters
    ----------
    n_systems : int
        True systems per setting.

    Returns
    -------
    list of SafetySetting
    """
    return settings(n_systems)


def fast_settings(n_systems=FAST_SYSTEMS):
    """The fast grid (``FAST``): three plants (one with 4 states), one eps, one wide case from a
    displaced ``x0`` and one tight case from rest, both kinds; a few hundred systems.

    Parameters
    ----------
    n_systems : int
        True systems per setting.

    Returns
    -------
    list of SafetySetting
    """
    return settings(n_systems, names=FAST["names"], eps=FAST["eps"], cases=FAST["cases"])
