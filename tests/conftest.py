"""Suite-wide ordering: the install test (minutes of pip in a fresh venv) goes first.

``make test`` runs the suite on pytest-xdist workers, one file to a worker at
a time (``--dist loadfile``, so module fixtures are built once), in collection
order (``--no-loadscope-reorder``: xdist would start the largest files first
and leave this one-test file to the end); started first, the install test runs
beside the rest of the suite instead of after it.
"""


def pytest_collection_modifyitems(session, config, items):
    items.sort(key=lambda item: item.path.name != "test_install.py")  # stable: the rest keep their order
