"""Polytopes ``{x : F x <= b}`` for the state and input constraint sets of (2.1)."""
from dataclasses import dataclass

import numpy as np

from ..validation import (MAX_DIM, as_matrix, as_nonneg, as_positive, as_positive_int,
                          as_real_array, as_vector)


@dataclass(frozen=True)
class Polytope:
    """The set ``{x : F x <= b}``.

    Attributes
    ----------
    F : numpy.ndarray, shape (m, n)
        Constraint rows (none all zero).
    b : numpy.ndarray, shape (m,)
        Right-hand sides.
    """

    F: np.ndarray
    b: np.ndarray

    def __post_init__(self):
        F = as_matrix(self.F, "F")
        b = as_vector(self.b, "b")
        if b.size != F.shape[0]:
            raise ValueError(f"b must have one entry per row of F ({F.shape[0]}), got {b.size}")
        if np.any(np.all(F == 0, axis=1)):
            raise ValueError("F has an all-zero row; drop it (it constrains nothing or everything)")
        object.__setattr__(self, "F", F)
        object.__setattr__(self, "b", b)

    @classmethod
    def box(cls, dim, radius):
        """The box ``{x : ||x||_inf <= radius}`` in ``R^dim``.

        Parameters
        ----------
        dim : int
            Dimension, in ``[1, MAX_DIM]`` (:data:`cslqr_lib.validation.MAX_DIM`).
        radius : float
            Radius, ``> 0``.

        Returns
        -------
        Polytope
            With ``F = [I; -I]`` and ``b = radius``.
        """
        dim = as_positive_int(dim, "dim", MAX_DIM)
        radius = as_positive(radius, "radius")
        F = np.vstack([np.eye(dim), -np.eye(dim)])
        return cls(F, np.full(2 * dim, radius))

    @property
    def dim(self):
        """Dimension ``n`` of the space (columns of ``F``)."""
        return self.F.shape[1]

    @property
    def n_rows(self):
        """Number ``m`` of constraint rows."""
        return self.F.shape[0]

    def contains(self, x, tol=1e-9):
        """True when ``F x <= b + tol``.

        Parameters
        ----------
        x : array_like, shape (dim,) or (T, dim)
            One point, or ``T`` points (all must be inside); a NaN or infinite point is in no
            polytope.
        tol : float, optional
            Slack on every row, ``>= 0``.

        Returns
        -------
        bool

        Raises
        ------
        TypeError, ValueError
            For a complex or non-numeric ``x``, one of another dimension, or a bad ``tol``.
        """
        x = as_real_array(x, "x", f"a point in R^{self.dim}")
        if x.ndim not in (1, 2) or x.shape[-1] != self.dim:
            raise ValueError(f"x must have shape ({self.dim},) or (T, {self.dim}) (points of "
                             f"R^{self.dim}), got {x.shape}")
        tol = as_nonneg(tol, "tol")
        if not np.all(np.isfinite(x)):
            return False
        return bool(np.all(x @ self.F.T <= self.b + tol))

    def linf_radius(self):
        """``r = max_{x in P} ||x||_inf`` (Appendix B), by one LP per coordinate sign.

        Returns
        -------
        float
            The radius; ``inf`` for an unbounded polytope.
        """
        from scipy.optimize import linprog
        r = 0.0
        for i in range(self.dim):
            for sgn in (1.0, -1.0):
                c = np.zeros(self.dim)
                c[i] = -sgn
                sol = linprog(c, A_ub=self.F, b_ub=self.b, bounds=[(None, None)] * self.dim,
                              method="highs")
                if sol.status == 3:
                    return np.inf
                if sol.status != 0:
                    raise ValueError(f"could not compute the radius of the polytope: {sol.message}")
                r = max(r, -sol.fun)
        return r
