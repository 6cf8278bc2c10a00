"""Shared by the host3r_data tests: the ctest fixture's folder (fixture.py) and its cases."""
import json
import os


def require_fixture():
    """The fixture folder; raises (the test fails, never skips) when fixture.py has not run."""
    d = os.environ.get("HOST3R_DATA_FIXTURE", "")
    if not os.path.isfile(os.path.join(d, "cases.json")):
        raise RuntimeError("HOST3R_DATA_FIXTURE=%r has no cases.json: run python/tests/fixture.py TOOL DIR first "
                           "(ctest runs it as the host3r_data_fixture test)" % d)
    return d


def cases():
    with open(os.path.join(require_fixture(), "cases.json")) as f:
        return json.load(f)


def source_dir():
    return os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
