"""Analysis of controllers on given systems: closed loops and their responses and costs,
simulation, worst-case tubes and exact worst cases, brute force over disturbance vertices,
model errors, the engine-independent Gram-LMI reference of (3.6), and safety at scale: model
errors on the boundary of the uncertainty set (:mod:`.boundary`), the worst admissible
disturbance (:mod:`.adversary`), one controller checked on many true systems (:mod:`.safety`);
the benchmark's grid and report are ``benchmarks/safety_grid.py`` and ``safety_report.py``."""
