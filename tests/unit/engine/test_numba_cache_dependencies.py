"""numba's on-disk cache cannot go stale across files.

numba renews the cache of a compiled function (``cache=True``) only when the function's own
source file changes, yet the cached machine code holds every compiled function it calls from
other modules. A module of riskroute whose cached kernels call kernels of another module
therefore records that module's SHA-256 in ``NUMBA_CACHE_DEPENDS`` (its first 16 hex digits):
an edit of the callee fails this test until the caller's line is updated, and updating it
changes the caller's file, which renews its cache. Found by the static imports of every module
with cached kernels, transitively (a caller's cache holds its callees' callees too).
"""

from __future__ import annotations

import ast
import hashlib
from pathlib import Path

from helpers import REPO

PACKAGE = REPO / "riskroute"


def _cached_modules() -> dict[str, Path]:
    """Dotted name -> file of every module with a cached numba function."""
    out = {}
    for path in PACKAGE.rglob("*.py"):
        if "cache=True" in path.read_text(encoding="utf-8"):
            name = ".".join(path.relative_to(REPO).with_suffix("").parts)
            out[name] = path
    return out


def _imports(path: Path, candidates: dict[str, Path]) -> set[str]:
    """The modules of ``candidates`` that ``path`` imports at its top level."""
    found = set()
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.ImportFrom) and node.module in candidates:
            found.add(node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name in candidates)
    return found


def _declared(path: Path) -> dict[str, str] | None:
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "NUMBA_CACHE_DEPENDS" for t in node.targets
        ):
            return ast.literal_eval(node.value)
    return None


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


def test_every_cross_file_kernel_call_records_its_callee():
    modules = _cached_modules()
    direct = {name: _imports(path, modules) for name, path in modules.items()}
    problems = []
    for name, path in sorted(modules.items()):
        needed, todo = set(), list(direct[name])
        while todo:  # transitively
            callee = todo.pop()
            if callee not in needed and callee != name:
                needed.add(callee)
                todo.extend(direct[callee])
        want = {str(modules[m].relative_to(REPO)): _digest(modules[m]) for m in sorted(needed)}
        have = _declared(path)
        if want and have != want:
            problems.append(f"{path.relative_to(REPO)}: NUMBA_CACHE_DEPENDS = {want!r}")
        elif not want and have:
            problems.append(f"{path.relative_to(REPO)}: NUMBA_CACHE_DEPENDS calls nothing")
    assert problems == [], "update (renews numba's cache of these modules):\n" + "\n".join(problems)


def test_the_known_cross_file_calls_are_found():
    """The check has something to check: the ground step calls the terrain kernels, the
    parachute's integrator the DOP853 step."""
    modules = _cached_modules()
    assert "riskroute.engine._terrain_kernels" in _imports(
        modules["riskroute.engine._ground_kernels"], modules
    )
    assert "riskroute.descent._dop853" in _imports(modules["riskroute.descent._two_phase"], modules)
