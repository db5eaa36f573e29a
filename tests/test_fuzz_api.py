"""A generated fuzz of the public API (issue 15, 'Every public entry point checked the same way').

For every public function and constructor of ``cslqr_lib`` (``__all__``) and every argument, a list
of bad values of the argument's kind (wrong type, complex, NaN, inf, negative, zero, wrong shape
or dimension, a string for a flag, a bad ``rng``, a bad solver name) is tried on an otherwise good
call. Each case must raise a ``ValueError`` or ``TypeError`` (subclasses such as
``cl.InfeasibleError`` and ``cl.DataError`` count) whose message names the argument, within
``TIMEOUT`` seconds (``signal.setitimer``: a runaway case fails instead of hanging). numpy's
ComplexWarning is an error here, so a complex array cast silently to real fails too. The cases run
in-process; the good calls at the end show that the harness lets good input through, and the
``REPORTED`` cases are the wrong answers of the issue's report.
"""
import re
import signal
import warnings

import control as ct
import numpy as np
import pytest

import cslqr_lib as cl
import cslqr_lib.plotting  # noqa: F401  (attaches SynthesisResult.plot, fuzzed below)
from cslqr_lib.sls.solver import ProvenInfeasible
from cslqr_lib.sls.synthesis import SynthesisResult

TIMEOUT = 5.0
NAN, INF = float("nan"), float("inf")


class Timeout(Exception):
    """A case ran longer than TIMEOUT (not a ValueError/TypeError: the case fails)."""


@pytest.fixture(autouse=True)
def _time_limit():
    def handler(signum, frame):
        raise Timeout(f"the case ran longer than {TIMEOUT} s")
    old = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, TIMEOUT)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", np.exceptions.ComplexWarning)
            yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


# ------------------------------------------------------------------------------- good arguments

DI = cl.double_integrator()
ONE = cl.LinearSystem([[0.5]], [[1.0]])                       # a 1-state plant
UNC = cl.Uncertainty.uniform(0.01)
PROB = cl.ConstrainedLQR(system=DI, Q=np.eye(2), R=np.eye(1), X=cl.Polytope.box(2, 8.0),
                         U=cl.Polytope.box(1, 4.0), x0=np.zeros(2), sigma_w=0.1)
PROB_ARGS = dict(system=DI, Q=np.eye(2), R=np.eye(1), X=cl.Polytope.box(2, 8.0),
                 U=cl.Polytope.box(1, 4.0), x0=np.zeros(2), sigma_w=0.1)
TAPS = 0.3 * np.random.default_rng(0).standard_normal((3, 2, 2))
HUGE = np.full((3, 2, 2), 1e308)                                  # finite taps whose norms overflow
PHI_X = np.stack([np.eye(2), 0.5 * np.eye(2), 0.1 * np.eye(2)])             # (3, 2, 2)
PHI_U = -0.2 * np.ones((3, 1, 2))                                           # (3, 1, 2)
CTRL = cl.SLSController(PHI_X, PHI_U)                                       # n = 2, d = 1
K = np.array([[-0.5, -1.0]])
F = np.vstack([np.eye(2), -np.eye(2)])
OTHER_RESULT = SynthesisResult(problem=None, L=1, phi_x=np.eye(3)[None], phi_u=np.zeros((1, 1, 3)),
                               V=np.zeros((3, 3)), gamma=0.0, tau=0.0, cost=0.0, bound=0.0)


def _data(T=80, seed=0):
    rng = np.random.default_rng(seed)
    w = rng.uniform(-0.1, 0.1, (T, 2))
    eta = rng.uniform(-0.5, 0.5, (T, 1))
    tr = cl.simulate(DI, K, np.zeros(2), w, eta)
    return tr.x, tr.u


X_DATA, U_DATA = _data()
RESULT = cl.synthesize(PROB, 5, uncertainty=UNC)                 # a robust design on DI
DISCRETE = ct.ss(DI.A, DI.B, np.eye(2), 0, dt=0.1)
CONTINUOUS = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), 0)
BAD_PLANTS = [("transfer_function", ct.tf([1.0], [1.0, 1.0])),
              ("output_not_state", ct.ss(DI.A, DI.B, [[1.0, 0.0]], 0, dt=0.1)),
              ("feedthrough", ct.ss(DI.A, DI.B, np.eye(2), [[1.0], [0.0]], dt=0.1)),
              ("nan", ct.ss(np.full((2, 2), NAN), DI.B, np.eye(2), 0, dt=0.1)),
              ("no_timebase", ct.ss(DI.A, DI.B, np.eye(2), 0, dt=None))]


class _StepOnly:
    def step(self, x):
        return np.zeros(1)


# --------------------------------------------------------------------- bad values, by kind

def _matrix(shape):
    p, m = shape
    return [("str", "abc"), ("none", None), ("complex", (1 + 1j) * np.ones(shape)),
            ("complex_list", [[1 + 1j] * m] * p), ("nan", np.full(shape, NAN)),
            ("inf", np.full(shape, INF)), ("1d", np.ones(p * m)), ("3d", np.ones((1,) + shape)),
            ("empty", np.zeros((0, m))), ("ragged", [[1.0] * (m + 1), [1.0]]),
            ("wrong_shape", np.ones((p + 1, m + 1))), ("object", np.array([[object()] * m] * p))]


def _vector(size):
    return [("str", "abc"), ("none", None), ("complex", (1 + 1j) * np.ones(size)),
            ("nan", np.full(size, NAN)), ("inf", np.full(size, INF)),
            ("2d", np.ones((size + 1, size + 1))), ("wrong_size", np.ones(size + 1)),
            ("object", np.array([object()] * size))]


def _taps(shape):
    return [("str", "abc"), ("none", None), ("complex", (1 + 1j) * np.ones(shape)),
            ("nan", np.full(shape, NAN)), ("inf", np.full(shape, INF)), ("1d", np.ones(4)),
            ("4d", np.ones((1,) + shape)), ("empty", np.zeros((0,) + shape[1:]))]


REAL = [("str", "0.1"), ("none", None), ("complex", 0.1 + 1j), ("nan", NAN), ("inf", INF),
        ("bool", True), ("list", [0.1])]
NONNEG = REAL + [("negative", -0.1)]
POSITIVE = NONNEG + [("zero", 0.0)]
# a float or one bound per input (the plants here have d = 1, so [0.1] is a good value)
EXCITATION = [v for v in NONNEG if v[0] != "list"] + [
    ("wrong_length", [0.1, 0.2]), ("negative_entry", [-0.1]), ("nan_entry", [NAN])]
UNIT = NONNEG + [("one", 1.0), ("above_one", 1.5)]
OPEN_UNIT = UNIT + [("zero", 0.0)]
POSINT = [("float", 2.5), ("float_int", 3.0), ("str", "3"), ("none", None), ("bool", True),
          ("zero", 0), ("negative", -1), ("huge", 10 ** 9), ("nan", NAN), ("complex", 1j)]
BOOL = [("str_no", "no"), ("str_yes", "yes"), ("str_false", "False"), ("int_zero", 0),
        ("int_one", 1), ("none", None), ("float", 1.0), ("array", np.array([True]))]
RNG = [("negative", -1), ("float", 1.5), ("str", "seed"), ("list", [1, 2]), ("bool", True),
       ("complex", 1j), ("random_state", np.random.RandomState(0)), ("nan", NAN)]
SOLVER = [("not_installed", "MOSEK"), ("unknown", "nosuch"), ("int", 3), ("empty", ""),
          ("not_conic", "OSQP"), ("lp_only", "HIGHS")]


def _but(values, *labels):
    """``values`` without the named ones (e.g. ``"none"`` where ``None`` is a good value)."""
    return [(label, v) for label, v in values if label not in labels]


def _objects(bad_class_value):
    return [("none", None), ("str", "abc"), ("int", 3), ("wrong_class", bad_class_value)]


# ------------------------------------------------------------- entry points and their arguments

def _unbound(cls, method, **init):
    """A bound method of a good instance, called with the fuzzed keyword arguments."""
    return lambda **kw: getattr(cls(**init), method)(**kw)


# (name, callable, good keyword arguments, {argument: bad values})
ENTRIES = [
    ("LinearSystem", cl.LinearSystem, dict(A=DI.A, B=DI.B),
     dict(A=_matrix((2, 2)) + [("not_square", np.ones((2, 3)))], B=_matrix((2, 1)))),
    ("LinearSystem[dt]", cl.LinearSystem, dict(A=DI.A, B=DI.B, dt=0.1),
     dict(dt=_but(POSITIVE, "none"))),
    ("LinearSystem.from_control", cl.LinearSystem.from_control, dict(sys=DISCRETE, dt=0.1),
     dict(sys=_objects(DI) + BAD_PLANTS, dt=_but(POSITIVE, "none") + [("conflicting", 0.05)])),
    ("LinearSystem.from_control[continuous]", cl.LinearSystem.from_control,
     dict(sys=CONTINUOUS, dt=0.1), dict(dt=POSITIVE)),
    ("LinearSystem.to_statespace", DI.to_statespace, dict(dt=0.1),
     dict(dt=_but(POSITIVE, "none"))),
    ("LinearSystem.is_stabilizable", _unbound(cl.LinearSystem, "is_stabilizable", A=DI.A, B=DI.B),
     dict(tol=1e-9), dict(tol=NONNEG + [("one", 1.0)])),
    ("Uncertainty", cl.Uncertainty, dict(eps_A_2=0.1, eps_B_2=0.1, eps_A_inf=0.1, eps_B_inf=0.1),
     {name: NONNEG for name in ("eps_A_2", "eps_B_2", "eps_A_inf", "eps_B_inf")}),
    ("Uncertainty.uniform", cl.Uncertainty.uniform, dict(eps=0.1), dict(eps=NONNEG)),
    ("Uncertainty.times", UNC.times, dict(eps=2.0), dict(eps=NONNEG)),
    ("Scaling", cl.Scaling, dict(s=[8.0, 8.0], t=[4.0]),
     {name: _but(_vector(2), "wrong_size") + [("zero", [1.0, 0.0]), ("negative", [-1.0, 1.0])]
      for name in ("s", "t")}),
    ("Scaling.from_boxes", cl.Scaling.from_boxes, dict(prob=PROB), dict(prob=_objects(DI))),
    ("Scaling.problem", _unbound(cl.Scaling, "problem", s=[8.0, 8.0], t=[4.0]),
     dict(prob=PROB), dict(prob=_objects(DI))),
    ("Scaling.uncertainty", _unbound(cl.Scaling, "uncertainty", s=[8.0, 8.0], t=[4.0]),
     dict(uncertainty=UNC, stated_in="user"),
     dict(uncertainty=_objects(DI), stated_in=[("unknown", "physical"), ("int", 3), ("none", None)])),
    ("Scaling.to_user", _unbound(cl.Scaling, "to_user", s=[8.0, 8.0], t=[4.0]),
     dict(phi_x=PHI_X, phi_u=np.zeros((3, 1, 2))),
     dict(phi_x=_taps((3, 2, 2)), phi_u=_taps((3, 1, 2)))),
    ("Polytope", cl.Polytope, dict(F=F, b=np.ones(4)),
     dict(F=_matrix((4, 2)) + [("zero_row", np.zeros((4, 2)))], b=_vector(4))),
    ("Polytope.box", cl.Polytope.box, dict(dim=2, radius=1.0),
     dict(dim=POSINT, radius=POSITIVE)),
    ("Polytope.box per coordinate", cl.Polytope.box, dict(dim=2, radius=[1.0, 2.0]),
     dict(radius=_vector(2) + [("one_zero", [1.0, 0.0]), ("one_negative", [-1.0, 2.0])])),
    ("Polytope.interval", cl.Polytope.interval, dict(lower=[-1.0, -2.0], upper=[1.0, 3.0]),
     dict(lower=_vector(2) + [("above_upper", [2.0, -2.0])],
          upper=_vector(2) + [("equal_lower", [-1.0, 3.0])])),
    ("Polytope.contains", _unbound(cl.Polytope, "contains", F=F, b=np.ones(4)),
     dict(x=np.zeros(2), tol=1e-9),
     dict(x=[("str", "abc"), ("none", None), ("complex", (1 + 1j) * np.ones(2)),
             ("wrong_dim", np.zeros(3)), ("3d", np.zeros((1, 1, 2))), ("scalar", 0.0)],
          tol=NONNEG)),
    ("ConstrainedLQR", cl.ConstrainedLQR, PROB_ARGS,
     dict(system=_objects(cl.Polytope.box(2, 1.0)), Q=_matrix((2, 2)), R=_matrix((1, 1)),
          X=_objects(DI) + [("wrong_dim", cl.Polytope.box(3, 8.0))],
          U=_objects(DI) + [("wrong_dim", cl.Polytope.box(2, 4.0))],
          x0=_vector(2) + [("outside", np.array([9.0, 0.0]))], sigma_w=NONNEG)),
    ("ConstrainedLQR.replace", PROB.replace, dict(x0=np.ones(2)),
     dict(x0=_vector(2), sigma_w=NONNEG, Z=[("unknown_field", 1.0)])),
    ("SLSController", cl.SLSController, dict(phi_x=PHI_X, phi_u=PHI_U),
     dict(phi_x=_taps((3, 2, 2)) + [("not_identity", 2 * PHI_X), ("not_square", np.ones((3, 2, 3)))],
          phi_u=_taps((3, 1, 2)) + [("other_L", np.ones((4, 1, 2))),
                                     ("other_n", np.ones((3, 1, 3)))],
          dt=_but(POSITIVE, "none"))),
    ("SLSController.to_statespace", _unbound(cl.SLSController, "to_statespace", phi_x=PHI_X,
                                             phi_u=PHI_U), dict(dt=0.1),
     dict(dt=_but(POSITIVE, "none"))),
    ("SynthesisResult.to_statespace", RESULT.to_statespace, dict(dt=0.1),
     dict(dt=_but(POSITIVE, "none"))),
    ("SynthesisResult.true_cost", RESULT.true_cost, dict(system=DI),
     dict(system=_objects(UNC) + [("other_plant", ONE)])),
    ("SynthesisResult.margins", RESULT.margins, dict(system=DI, x0=None),
     dict(system=_objects(UNC) + [("other_plant", ONE)], x0=_but(_vector(2), "none"))),
    ("SynthesisResult.tube", RESULT.tube, dict(system=None, horizon=10),
     dict(system=_but(_objects(UNC), "none") + [("other_plant", ONE)],
          horizon=_but(POSINT, "none"))),
    ("SynthesisResult.plot", RESULT.plot, dict(system=None, coordinate=0, signal="x"),
     dict(coordinate=[("negative", -1), ("too_big", 2), ("float", 0.5), ("str", "0"),
                      ("bool", True)],
          signal=[("other", "y"), ("int", 1), ("none", None)], horizon=_but(POSINT, "none"),
          system=_but(_objects(UNC), "none"))),
    ("SLSController.step", _unbound(cl.SLSController, "step", phi_x=PHI_X, phi_u=PHI_U),
     dict(x=np.ones(2)), dict(x=_vector(2))),
    ("double_integrator", cl.double_integrator, dict(dt=0.1), dict(dt=POSITIVE)),
    ("h2_norm", cl.h2_norm, dict(taps=TAPS), dict(taps=_taps((3, 2, 2)) + [("overflow", HUGE)])),
    ("l1_norm", cl.l1_norm, dict(taps=TAPS), dict(taps=_taps((3, 2, 2)) + [("overflow", HUGE)])),
    ("hinf_norm", cl.hinf_norm, dict(taps=TAPS, rtol=1e-4),
     dict(taps=_taps((3, 2, 2)), rtol=POSITIVE + [("tiny", 1e-15), ("above_one", 2.0)])),
    ("hinf_bounds", cl.hinf_bounds, dict(taps=TAPS, rtol=1e-4, n_grid=65, max_iter=60),
     dict(taps=_taps((3, 2, 2)) + [("overflow", HUGE)],
          rtol=POSITIVE + [("tiny", 1e-15), ("above_one", 2.0)],
          n_grid=_but(POSINT, "none") + [("one", 1), ("below_fft", 2)],
          max_iter=[("negative", -1), ("float", 2.5), ("str", "a"), ("huge", 10 ** 6)])),
    ("l1_robustness", cl.l1_robustness,
     dict(phi_x=PHI_X, phi_u=PHI_U, V=np.zeros((2, 2)), eps_A_inf=0.1, eps_B_inf=0.1,
          paper_l1=False),
     dict(phi_x=_taps((3, 2, 2)), phi_u=_taps((3, 1, 2)) + [("other_L", np.ones((2, 1, 2)))],
          V=_but(_matrix((2, 2)), "none"), eps_A_inf=NONNEG, eps_B_inf=NONNEG, paper_l1=BOOL)),
    ("worst_case_values", cl.worst_case_values,
     dict(F=F, taps=PHI_X, x0=np.ones(2), sigma_w=0.1, c_tau=0.0, start_k=1),
     dict(F=_matrix((4, 2)), taps=_taps((3, 2, 2)) + [("other_p", np.ones((3, 3, 2)))],
          x0=_vector(2), sigma_w=NONNEG, c_tau=NONNEG,
          start_k=[("two", 2), ("negative", -1), ("str", "1"), ("float", 0.5), ("bool", True)])),
    ("perturb", cl.perturb, dict(system=DI, uncertainty=UNC, rng=0),
     dict(system=_objects(UNC), uncertainty=_objects(DI), rng=RNG)),
    ("sample_in_uncertainty", cl.sample_in_uncertainty, dict(system=DI, uncertainty=UNC, rng=0),
     dict(system=_objects(UNC), uncertainty=_objects(DI), rng=RNG)),
    ("simulate", cl.simulate,
     dict(system=DI, controller=K, x0=np.zeros(2), w=np.zeros((5, 2)), eta=np.zeros((5, 1))),
     dict(system=_objects(UNC),
          controller=[("none", None), ("str", "abc"), ("list_of_str", [["a", "b"]]),
                      ("complex", (1 + 1j) * K), ("nan", np.full((1, 2), NAN)),
                      ("wrong_shape", np.ones((2, 2))), ("transposed", K.T),
                      ("step_only", _StepOnly()), ("result", OTHER_RESULT)],
          x0=_vector(2), w=_matrix((5, 2)), eta=_but(_matrix((5, 1)), "none"))),
    ("synthesize", cl.synthesize,
     dict(prob=PROB, L=5, uncertainty=UNC, gamma=0.5, tau=0.5, sigma_eta=0.0, paper_l1=False,
          solver=None),
     dict(prob=_objects(DI), L=POSINT, uncertainty=[("str", "abc"), ("int", 3),
                                                   ("wrong_class", DI)],
          gamma=_but(UNIT, "none"), tau=_but(UNIT, "none"), sigma_eta=EXCITATION, paper_l1=BOOL, solver=SOLVER)),
    ("largest_certifiable_eps", cl.largest_certifiable_eps,
     dict(prob=PROB, L=5, sigma_eta=0.0, rtol=0.04, max_probes=4),
     dict(prob=_objects(DI), L=POSINT, sigma_eta=NONNEG,
          rtol=POSITIVE + [("tiny", 1e-9), ("above_one", 2.0)],
          max_probes=POSINT + [("huge", 10 ** 6)],
          budget=[("str", "abc"), ("wrong_class", DI),
                  ("no_inf_budget", cl.Uncertainty(0.1, 0.1, 0.0, 0.1))],
          optimise_probes=BOOL, progress=[("str", "abc"), ("int", 3)])),
    ("constrained_optimum", cl.constrained_optimum, dict(prob=PROB, L=5, rtol=0.5, L_max=10),
     dict(prob=_objects(DI), L=POSINT, rtol=OPEN_UNIT, L_max=POSINT)),
    ("smallest_tau", cl.smallest_tau, dict(prob=PROB, uncertainty=UNC, L=5, paper_l1=False),
     dict(prob=_objects(DI), uncertainty=_objects(DI), L=POSINT, paper_l1=BOOL)),
    ("robustness_gap", cl.robustness_gap, dict(true_prob=PROB, uncertainty=UNC, L=5),
     dict(true_prob=_objects(DI), uncertainty=_objects(DI), L=POSINT, paper_l1=BOOL)),
    ("robustness_gap_details", cl.robustness_gap_details,
     dict(true_prob=PROB, uncertainty=UNC, L=5, factor=2),
     dict(true_prob=_objects(DI), uncertainty=_objects(DI), L=POSINT, paper_l1=BOOL,
          phi_star=[("str", "abc"), ("wrong_class", DI), ("other_plant", OTHER_RESULT)],
          factor=[("four", 4), ("float", 2.5), ("str", "2"), ("bool", True), ("none", None)])),
    ("least_squares", cl.least_squares, dict(x=X_DATA, u=U_DATA),
     dict(x=_matrix((81, 2)), u=_matrix((80, 1)))),
    ("bootstrap_uncertainty", cl.bootstrap_uncertainty,
     dict(x=X_DATA, u=U_DATA, confidence=0.9, n_boot=40, rng=0, method="fixed-design"),
     dict(x=_matrix((81, 2)), u=_matrix((80, 1)), confidence=OPEN_UNIT, n_boot=POSINT, rng=RNG,
          method=[("unknown", "bogus"), ("int", 3)], resample_eta=BOOL, input_lags=POSINT,
          min_length=_but(POSINT, "none"), min_excitation=[("negative", -0.1), ("one", 1.0), ("nan", NAN)])),
    ("bootstrap_uncertainty[closed-loop]", cl.bootstrap_uncertainty,
     dict(x=X_DATA, u=U_DATA, confidence=0.9, n_boot=40, rng=0, controller=K),
     dict(controller=[("str", "abc"), ("complex", (1 + 1j) * K), ("wrong_shape", np.ones((2, 2))),
                      ("other_plant", cl.SLSController(np.eye(3)[None], np.zeros((1, 1, 3))))])),
    ("safe_learning_loop", cl.safe_learning_loop,
     dict(true_system=DI, prob=PROB, prior=UNC, L=5, sigma_eta=0.2, episodes=1, T=60,
          confidence=0.9, rng=0, n_boot=40, final_T=0, evaluate=False),
     dict(true_system=_objects(UNC) + [("other_plant", ONE)], prob=_objects(DI),
          prior=_objects(DI), L=POSINT, sigma_eta=EXCITATION, episodes=POSINT,
          T=POSINT + [("wrong_count", [60, 60])], confidence=OPEN_UNIT, rng=RNG, n_boot=POSINT,
          backoff=[("float", 0.5), ("str", "half"), ("empty", ()), ("above_one", (1.5,))],
          final_T=[("negative", -1), ("float", 2.5), ("str", "3")], evaluate=BOOL,
          L_star=_but(POSINT, "none"), redesign_unchanged=BOOL)),
]


def _cases():
    for entry, fn, good, bad in ENTRIES:
        for arg, values in bad.items():
            for label, value in values:
                yield pytest.param(fn, good, arg, value, id=f"{entry}-{arg}-{label}")


CASES = list(_cases())


def _names(message, arg):
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(arg)}(?![A-Za-z0-9_])", message) is not None


@pytest.mark.parametrize("fn,good,arg,value", CASES)
def test_bad_argument_is_named(fn, good, arg, value):
    with pytest.raises((ValueError, TypeError)) as info:
        fn(**dict(good, **{arg: value}))
    assert _names(str(info.value), arg), f"the message does not name {arg!r}: {info.value}"


def test_enough_cases_over_every_public_callable():
    assert len(CASES) >= 300
    fuzzed = {entry.split(".")[0].split("[")[0] for entry, *_ in ENTRIES}
    public = {name for name in cl.__all__ if callable(getattr(cl, name))
              and not isinstance(getattr(cl, name), type(Exception))
              and not (isinstance(getattr(cl, name), type) and issubclass(getattr(cl, name), Exception))}
    containers = {"CertifiableEps", "GapDetails", "LearningHistory", "SynthesisResult", "Trajectory"}
    assert public - containers <= fuzzed, sorted(public - containers - fuzzed)


# ---------------------------------------------------------------- the wrong answers reported

def _raises(exc, arg, fn, *args, **kw):
    with pytest.raises(exc) as info:
        fn(*args, **kw)
    assert _names(str(info.value), arg), str(info.value)
    return info.value


COMPLEX = (1 + 1j) * np.ones((3, 2, 2))
REPORTED = [
    pytest.param(lambda: _raises(TypeError, "taps", cl.hinf_norm, COMPLEX), id="hinf_norm-complex"),
    pytest.param(lambda: _raises(TypeError, "taps", cl.hinf_bounds, COMPLEX), id="hinf_bounds-complex"),
    pytest.param(lambda: _raises(TypeError, "taps", cl.h2_norm, COMPLEX), id="h2_norm-complex"),
    pytest.param(lambda: _raises(TypeError, "taps", cl.l1_norm, COMPLEX), id="l1_norm-complex"),
    pytest.param(lambda: _raises(TypeError, "A", cl.LinearSystem, (1 + 1j) * DI.A, DI.B),
                 id="LinearSystem-complex"),
    pytest.param(lambda: _raises(TypeError, "x0", PROB.replace, x0=np.array([1j, 0])),
                 id="ConstrainedLQR-x0-complex"),
    pytest.param(lambda: _raises(TypeError, "w", cl.simulate, DI, K, np.zeros(2),
                                 (1 + 1j) * np.ones((3, 2))), id="simulate-w-complex"),
    pytest.param(lambda: _raises(TypeError, "x", cl.least_squares, X_DATA * (1 + 0j), U_DATA),
                 id="least_squares-complex"),
    pytest.param(lambda: _raises(ValueError, "rtol", cl.hinf_bounds, TAPS, rtol=0),
                 id="hinf_bounds-rtol-0"),
    pytest.param(lambda: _raises(ValueError, "rtol", cl.hinf_bounds, TAPS, rtol=-1),
                 id="hinf_bounds-rtol-negative"),
    pytest.param(lambda: _raises(ValueError, "rtol", cl.hinf_bounds, TAPS, rtol=NAN),
                 id="hinf_bounds-rtol-nan"),
    pytest.param(lambda: _raises(ValueError, "rtol", cl.hinf_norm, TAPS, rtol=0),
                 id="hinf_norm-rtol-0"),
    pytest.param(lambda: _raises(ValueError, "rtol", cl.hinf_norm, TAPS, rtol=-1),
                 id="hinf_norm-rtol-negative"),
    pytest.param(lambda: _raises(ValueError, "rtol", cl.hinf_norm, TAPS, rtol=NAN),
                 id="hinf_norm-rtol-nan"),
    pytest.param(lambda: _raises(ValueError, "controller", cl.simulate, ONE, CTRL, np.zeros(1),
                                 np.zeros((4, 1))), id="simulate-2-state-controller-1-state-plant"),
    pytest.param(lambda: _raises(TypeError, "paper_l1", cl.synthesize, PROB, 5, paper_l1="no"),
                 id="synthesize-paper_l1-no"),
    pytest.param(lambda: _raises(TypeError, "paper_l1", cl.smallest_tau, PROB, UNC, 5, "no"),
                 id="smallest_tau-paper_l1-no"),
    pytest.param(lambda: _raises(TypeError, "paper_l1", cl.robustness_gap, PROB, UNC, 5, "no"),
                 id="robustness_gap-paper_l1-no"),
    pytest.param(lambda: _raises(TypeError, "paper_l1", cl.l1_robustness, PHI_X, PHI_U, None,
                                 0.1, 0.1, "no"), id="l1_robustness-paper_l1-no"),
    pytest.param(lambda: _raises(ValueError, "solver", cl.synthesize, PROB, 5, solver="MOSEK"),
                 id="synthesize-solver-not-installed"),
]


@pytest.mark.parametrize("case", REPORTED)
def test_reported_wrong_answers(case):
    case()


def test_diverging_simulation_warns_with_the_step():
    unstable = cl.LinearSystem([[2.0]], [[1.0]])
    with pytest.warns(RuntimeWarning, match=r"simulate: the state became non-finite at step k = "
                                            r"\d+") as record:
        tr = cl.simulate(unstable, np.zeros((1, 1)), np.ones(1), np.zeros((2000, 1)))
    k = int(re.search(r"k = (\d+)", str(record[0].message)).group(1))
    assert np.all(np.isfinite(tr.x[:k])) and not np.isfinite(tr.x[k]).all()
    assert tr.x.shape == (2001, 1) and np.isnan(tr.x[k + 1:]).all()


def test_lower_case_solver_is_the_same_solver():
    lower = cl.synthesize(PROB, 5, uncertainty=UNC, gamma=0.5, tau=0.5, solver="clarabel")
    upper = cl.synthesize(PROB, 5, uncertainty=UNC, gamma=0.5, tau=0.5, solver="CLARABEL")
    assert lower.bound == upper.bound and np.array_equal(lower.phi_u, upper.phi_u)


def test_unknown_solver_lists_the_installed_ones():
    import cvxpy
    err = _raises(ValueError, "solver", cl.synthesize, PROB, 5, solver="MOSEK")
    assert all(name in str(err) for name in cvxpy.installed_solvers())


def test_proven_infeasible_is_an_infeasible_error():
    import cvxpy as cp
    from cslqr_lib.sls import solver
    x = cp.Variable()
    with pytest.raises(cl.InfeasibleError) as info:
        solver.solve(cp.Problem(cp.Minimize(x), [x >= 1, x <= 0]))
    assert isinstance(info.value, ProvenInfeasible) and info.value.family


# --------------------------------------------------------------------- good input gets through

GOOD = [
    pytest.param(lambda: cl.hinf_bounds(TAPS, rtol=1e-9, n_grid=3, max_iter=0), id="hinf_bounds-edges"),
    pytest.param(lambda: cl.hinf_norm(TAPS, rtol=1.0), id="hinf_norm-rtol-1"),
    pytest.param(lambda: cl.h2_norm(list(map(list, TAPS[0]))), id="h2_norm-list"),
    pytest.param(lambda: cl.Polytope.box(np.int64(2), np.float32(1.5)), id="box-numpy-scalars"),
    pytest.param(lambda: cl.perturb(DI, UNC, np.random.default_rng(1)), id="perturb-generator"),
    pytest.param(lambda: cl.perturb(DI, UNC, np.int64(3)), id="perturb-numpy-seed"),
    pytest.param(lambda: cl.sample_in_uncertainty(DI, UNC, None), id="sample-none"),
    pytest.param(lambda: cl.simulate(DI, CTRL, [0.0, 0.0], np.zeros((4, 2))), id="simulate-sls"),
    pytest.param(lambda: cl.simulate(DI, K.tolist(), np.zeros(2), np.zeros((4, 2))),
                 id="simulate-list-gain"),
    pytest.param(lambda: cl.l1_robustness(PHI_X, PHI_U, None, 0.1, 0.1, np.bool_(True)),
                 id="l1_robustness-numpy-bool"),
    pytest.param(lambda: cl.smallest_tau(PROB, UNC, 5, paper_l1=np.bool_(False)), id="smallest_tau"),
    pytest.param(lambda: cl.synthesize(PROB, 5, solver=" scs "), id="synthesize-nominal-scs"),
    pytest.param(lambda: cl.least_squares(X_DATA.tolist(), U_DATA), id="least_squares-lists"),
    pytest.param(lambda: cl.bootstrap_uncertainty(X_DATA, U_DATA, 0.9, 40, rng=0,
                                                  method="fixed-design", resample_eta=np.bool_(1)),
                 id="bootstrap-fixed-design"),
    pytest.param(lambda: PROB.X.contains(np.array([[INF, 0.0]])) is False, id="contains-inf-point"),
]


@pytest.mark.parametrize("call", GOOD)
def test_good_input_gets_through(call):
    assert call() is not None
