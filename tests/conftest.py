"""pytest's hook file for the whole suite. Its folder is on ``sys.path`` for every test module, so
``from helpers import …`` works from any subfolder; the helpers themselves live in ``helpers.py``.

Strict skips: with ``RISKROUTE_STRICT_SKIPS=1`` in the environment (``.ci/run`` sets it) a skipped
test or test module is reported as FAILED, whatever the reason (a missing optional dependency such
as casex, mpmath, jsonschema, WeasyPrint/Pango or Chromium, a missing committed file, an
``importorskip`` of a module that fails to import). CI therefore cannot pass with a check silently
not run. Locally, without the variable, a skip stays a skip with its reason.

The one allowed skip is :data:`ALLOWED_SKIP_REASONS`.
"""

from __future__ import annotations

import atexit
import gc
import os
import shutil
import tempfile

import pytest

STRICT_SKIPS = os.environ.get("RISKROUTE_STRICT_SKIPS") == "1"

#: One compute thread per pytest-xdist worker (the suite runs a worker per core): numba's
#: parallel loops, OpenMP and the BLAS would otherwise start a thread per core in every worker
#: and in every CLI subprocess a test starts, and fight over the cores. Measured on 2 cores:
#: 237 s → 216 s for the whole suite, no result changed (the engine's results do not depend on
#: the thread count). Set before numpy or numba is imported (this file is imported first); a
#: value the caller set is kept.
if os.environ.get("PYTEST_XDIST_WORKER"):
    for _name in (
        "NUMBA_NUM_THREADS",
        "OMP_NUM_THREADS",
        "OPENBLAS_NUM_THREADS",
        "MKL_NUM_THREADS",
    ):
        os.environ.setdefault(_name, "1")

#: The prepared rasters of polygon layers (riskroute/pipeline/polygons.py) go to a cache folder
#: of the test process's own, removed at its exit, not to the user's ~/.cache/riskroute (the
#: bundled configs/brooklyn_nta.yaml names a polygon layer). A folder the caller set is kept.
if not os.environ.get("RISKROUTE_CACHE_DIR"):
    os.environ["RISKROUTE_CACHE_DIR"] = tempfile.mkdtemp(prefix="riskroute-test-cache-")
    atexit.register(shutil.rmtree, os.environ["RISKROUTE_CACHE_DIR"], True)

#: The cyclic collector, tuned for a test process (not for the product, which the tests never
#: see do this): after collection the objects the imports made (numpy, scipy, matplotlib,
#: geopandas, dask, WeasyPrint: most of a worker's heap) go to the permanent generation, which
#: collections skip, and the youngest generation is collected every 10,000 allocations instead
#: of 700. Measured on the report tests (86 tests, matplotlib and WeasyPrint, which allocate the
#: most): the collector's pauses 10.1 s → 4.9 s of CPU, 7,600 collections → 850. Nothing is
#: left uncollected: the collector still runs, less often.
GC_YOUNG_THRESHOLD = 10_000


def pytest_collection_finish(session) -> None:
    """Freeze what collection imported and collect the young generation less often."""
    gc.collect()
    gc.freeze()
    gc.set_threshold(GC_YOUNG_THRESHOLD, *gc.get_threshold()[1:])


#: Skip reasons that stay skips under strict mode, each with why:
#: * "root reads files whatever their permissions": the old chmod-000 cases of the bad-input
#:   catalogue, which cannot work as root in-process; the same code paths are run for real by
#:   tests/contracts/test_unreadable_files.py (without the DAC capabilities when run as root).
ALLOWED_SKIP_REASONS = ("root reads files whatever their permissions",)


def _skip_reason(report) -> str:
    longrepr = report.longrepr
    if isinstance(longrepr, tuple) and len(longrepr) == 3:
        return str(longrepr[2])
    return str(longrepr)


def _fail_if_strict(report) -> None:
    if not (STRICT_SKIPS and report.skipped) or hasattr(report, "wasxfail"):
        return
    reason = _skip_reason(report)
    if any(allowed in reason for allowed in ALLOWED_SKIP_REASONS):
        return
    report.outcome = "failed"
    report.longrepr = (
        f"skipped under RISKROUTE_STRICT_SKIPS=1, where every check must run: {reason}"
    )


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    _fail_if_strict(outcome.get_result())


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    """Module-level skips (``pytest.importorskip`` at import) are collection reports."""
    outcome = yield
    _fail_if_strict(outcome.get_result())
