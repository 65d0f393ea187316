"""pytest's hooks for test_wq.py, which runs on every rank of an MPI job at once.

Every rank runs the same tests and agrees on every outcome, so rank 0's junit report
(--junitxml, read by scripts/check-test-cases) speaks for the job: the other ranks write none,
rather than four processes writing one file.
"""

import pytest
from mpi4py import MPI


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config):
    # Before the junitxml plugin's own pytest_configure opens the report.
    if MPI.COMM_WORLD.rank != 0:
        config.option.xmlpath = None
