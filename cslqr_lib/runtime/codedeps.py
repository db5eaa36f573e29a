"""Which ``cslqr_lib`` modules a computation depends on, read statically from the code.

The figure cache (:mod:`.cache`) and the sweep checkpoints (:mod:`.sweep`) must be
invalidated whenever code that produced a stored result changes. No list of modules is
written by hand: the dependencies of an *entry* are found with :mod:`ast`, without
importing anything:

* ``"model.section6"`` (a module): the module and, transitively, every ``cslqr_lib``
  module it imports (``import cslqr_lib as cl``, ``from ..sls import synthesis``,
  ``from .search import x``, also imports inside function bodies, e.g. the lazy
  ``from ..analysis.lmi import lmi_point`` of the synthesis).
* ``"figures.fig2b:Settings,compute"`` (a module and root objects): only the top-level
  objects of the module reachable from the roots by name (functions, classes and
  constants the roots mention, transitively, e.g. ``compute`` -> ``curve``), and the
  full closure of the imports those objects use. Plotting code of a panel (``plot``,
  ``table`` and what only they use, e.g. ``from . import style``) is therefore not part
  of the panel's data key.

``import cslqr_lib`` (or ``as cl``) depends on the package's ``__init__`` and so on every
module it re-exports (its lazy ``_EXPORTS`` table counts as imports); ``from pkg import name`` depends on the submodule ``pkg.name`` when
there is one, else on ``pkg`` itself. Imports of other packages are ignored (their
versions enter the keys separately). Hashes are taken over :func:`ast.dump` of the code,
so editing comments or layout invalidates nothing; docstrings count.
"""
import ast
import hashlib
from functools import lru_cache
from pathlib import Path

PACKAGE = "cslqr_lib"
PACKAGE_DIR = Path(__file__).resolve().parents[1]


def _absolute(name):
    """``"figures.fig2b"`` or ``"cslqr_lib.figures.fig2b"`` -> ``"cslqr_lib.figures.fig2b"``."""
    if not isinstance(name, str) or not name.strip():
        raise TypeError(f"module name must be a non-empty str, got {name!r}; "
                        f"give a dotted name such as 'figures.fig2b'")
    name = name.strip()
    if name == PACKAGE or name.startswith(PACKAGE + "."):
        return name
    return f"{PACKAGE}.{name}"


def module_file(name):
    """The source file of the ``cslqr_lib`` module ``name``, or ``None`` if there is none.

    Parameters
    ----------
    name : str
        Dotted module name, absolute (``"cslqr_lib.sls.search"``) or relative to the
        package (``"sls.search"``).

    Returns
    -------
    pathlib.Path or None
        ``<part>.py``, or ``<part>/__init__.py`` for a package.
    """
    parts = _absolute(name).split(".")[1:]
    base = PACKAGE_DIR.joinpath(*parts)
    for path in (base.with_suffix(".py") if parts else None, base / "__init__.py"):
        if path is not None and path.is_file():
            return path
    return None


@lru_cache(maxsize=None)
def _parse(path, mtime_ns, size):
    source = Path(path).read_text(encoding="utf-8")
    return ast.parse(source, filename=str(path))


def _tree(name):
    path = module_file(name)
    if path is None:
        raise ValueError(f"no module {_absolute(name)!r} under {PACKAGE_DIR}; "
                         f"name an existing cslqr_lib module (e.g. 'figures.fig2b')")
    st = path.stat()
    return path, _parse(str(path), st.st_mtime_ns, st.st_size)


def _is_package(name):
    path = module_file(name)
    return path is not None and path.name == "__init__.py"


def _import_bindings(node, module):
    """``[(bound name, target module), ...]`` of one ``Import``/``ImportFrom`` node of
    ``module`` (absolute dotted name); targets outside ``cslqr_lib`` are dropped."""
    out = []
    if isinstance(node, ast.Import):
        for alias in node.names:
            if alias.name == PACKAGE or alias.name.startswith(PACKAGE + "."):
                bound = alias.asname or alias.name.split(".")[0]
                out.append((bound, alias.name))
        return out
    if node.level:                                     # relative import
        here = module.split(".") if _is_package(module) else module.split(".")[:-1]
        if node.level > 1:
            here = here[:-(node.level - 1)]
        base = ".".join(here + ([node.module] if node.module else []))
    else:
        base = node.module or ""
    if not (base == PACKAGE or base.startswith(PACKAGE + ".")):
        return out
    for alias in node.names:
        if alias.name == "*":
            out.append(("*", base))
            continue
        sub = f"{base}.{alias.name}"
        out.append((alias.asname or alias.name, sub if module_file(sub) else base))
    return out


def _imports_anywhere(tree, module):
    """Every ``cslqr_lib`` module imported anywhere in ``tree`` (also in function bodies), and
    the modules of a package's lazy ``_EXPORTS`` table (:func:`_lazy_exports`)."""
    return {target for node in ast.walk(tree) if isinstance(node, (ast.Import, ast.ImportFrom))
            for _, target in _import_bindings(node, module)} | _lazy_exports(tree, module)


def _lazy_exports(tree, module):
    """The modules named by a top-level ``_EXPORTS = {"name": ".sub.module", ...}`` of a
    package (``cslqr_lib/__init__.py`` imports its public names on first use from there)."""
    out = set()
    for stmt in (tree.body if isinstance(tree, ast.Module) else ()):
        if (isinstance(stmt, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "_EXPORTS"
                                                 for t in stmt.targets)):
            for target in ast.literal_eval(stmt.value).values():
                if not target.startswith("."):
                    raise ValueError(f"{module}._EXPORTS: {target!r} is not a relative module "
                                     f"name (write '.sub.module')")
                out.add(f"{module}{target}")
    return out


def _defined_names(stmt):
    if isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        return {stmt.name}
    targets = []
    if isinstance(stmt, ast.Assign):
        targets = stmt.targets
    elif isinstance(stmt, (ast.AnnAssign, ast.AugAssign)):
        targets = [stmt.target]
    return {n.id for t in targets for n in ast.walk(t) if isinstance(n, ast.Name)}


def _reachable(tree, module, roots):
    """Top-level statements of ``tree`` reachable by name from ``roots``, and the
    ``cslqr_lib`` modules they import. Returns ``(statements in source order, modules)``."""
    body = list(tree.body)
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]                                           # module docstring
    defines, imports, always = {}, {}, []
    for stmt in body:
        if isinstance(stmt, (ast.Import, ast.ImportFrom)):
            for bound, target in _import_bindings(stmt, module):
                imports.setdefault(bound, set()).add(target)
            continue
        names = _defined_names(stmt)
        if not names:
            always.append(stmt)        # e.g. a top-level call or `if`: kept, conservatively
        for n in names:
            defines.setdefault(n, []).append(stmt)
    missing = [r for r in roots if r not in defines]
    if missing:
        raise ValueError(f"{module} defines no top-level {', '.join(map(repr, missing))}; "
                         f"name functions, classes or constants of that module")
    kept, deps = [], set(imports.get("*", ()))
    seen = set()
    todo = [s for r in roots for s in defines[r]] + always
    while todo:
        stmt = todo.pop()
        if id(stmt) in seen:
            continue
        seen.add(id(stmt))
        kept.append(stmt)
        deps |= _imports_anywhere(stmt, module)
        for node in ast.walk(stmt):
            if isinstance(node, ast.Name):
                todo.extend(defines.get(node.id, ()))
                deps |= imports.get(node.id, set())
    order = {id(s): i for i, s in enumerate(body)}
    return sorted(kept, key=lambda s: order[id(s)]), deps


def _split(entry):
    if not isinstance(entry, str):
        raise TypeError(f"dependency entry must be a str like 'figures.fig2b:Settings,compute', "
                        f"got {entry!r}")
    name, _, objs = entry.partition(":")
    roots = tuple(o.strip() for o in objs.split(",") if o.strip())
    return _absolute(name), roots


def dependencies(entries):
    """Every ``cslqr_lib`` module the ``entries`` depend on (module docstring).

    Parameters
    ----------
    entries : iterable of str
        ``"module"`` or ``"module:root1,root2"``, names relative to ``cslqr_lib`` or
        absolute.

    Returns
    -------
    tuple of str
        Sorted absolute module names, the entries' own modules included.

    Raises
    ------
    ValueError
        When a module does not exist or a root is not defined in it.
    """
    return tuple(sorted(_closure(entries)[0]))


def _closure(entries):
    full, partial = set(), {}
    todo = []
    for entry in entries:
        name, roots = _split(entry)
        path, tree = _tree(name)
        if roots:
            stmts, deps = _reachable(tree, name, roots)
            partial[name] = (roots, stmts)
            todo.extend(deps)
        else:
            todo.append(name)
    while todo:
        name = todo.pop()
        if name in full:
            continue
        full.add(name)
        _, tree = _tree(name)
        todo.extend(_imports_anywhere(tree, name))
    return full | set(partial), full, partial


def _fingerprint():
    """``(path, mtime, size)`` of every source file of the package: a cheap test of
    whether anything changed since a hash was memoised."""
    return tuple(sorted((str(p), p.stat().st_mtime_ns, p.stat().st_size)
                        for p in PACKAGE_DIR.rglob("*.py")))


def code_hash(entries):
    """sha256 (hex) of the code behind ``entries``: the :func:`ast.dump` of every module
    in their closure, and of only the reachable objects of partial entries.

    Parameters
    ----------
    entries : iterable of str
        As in :func:`dependencies`.

    Returns
    -------
    str
        64 hex digits.
    """
    entries = tuple([entries] if isinstance(entries, str) else entries)
    for entry in entries:
        _split(entry)                      # TypeError for anything but a str
    return _code_hash(entries, _fingerprint())


@lru_cache(maxsize=1024)
def _code_hash(entries, fingerprint):
    _, full, partial = _closure(entries)
    h = hashlib.sha256()
    for name in sorted(full):
        _, tree = _tree(name)
        h.update(f"\0module {name}\0".encode())
        h.update(ast.dump(tree).encode())
    for name in sorted(set(partial) - full):        # a full entry already covers its module
        roots, stmts = partial[name]
        h.update(f"\0objects {name}:{','.join(sorted(roots))}\0".encode())
        for stmt in stmts:
            h.update(ast.dump(stmt).encode())
    return h.hexdigest()
