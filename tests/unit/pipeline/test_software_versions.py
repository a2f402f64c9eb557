"""software_versions: read once per process, a new dict each call, the installed versions."""

from __future__ import annotations

from importlib import metadata

import numpy as np

from riskroute import __version__
from riskroute.pipeline.provenance import software_versions


def test_the_installed_versions_in_a_new_dict_each_call():
    first = software_versions()
    assert first["riskroute"] == __version__ and first["numpy"] == np.__version__
    assert first["scipy"] == metadata.version("scipy")
    assert first["numba"] == metadata.version("numba")
    first["numpy"] = "changed by a caller"
    second = software_versions()
    assert second is not first and second["numpy"] == np.__version__
