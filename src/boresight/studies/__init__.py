"""Studies at scale: parameter sweeps and Monte Carlo over scenarios (paper §IV, §VII).

A study (YAML, :class:`Study`) expands into cases, grid x variants x seeds, each one validated
scenario with a content-hash id; :func:`run_sweep` runs the unfinished ones on a local process
pool or a Dask cluster, records each atomically under ``<out>/cases/<id>/`` and rebuilds
``summary.csv`` and the figures from the records::

    from boresight.studies import load_study, run_sweep
    report = run_sweep(load_study("placement", ["duration_s=20"]), "sweeps/placement")
"""

from boresight.studies.cases import Case, case_id_of, expand_cases
from boresight.studies.execute import complexity_metrics, execute_case
from boresight.studies.runner import (
    DaskExecutor,
    InProcess,
    LocalPool,
    SweepError,
    SweepReport,
    make_executor,
    run_sweep,
)
from boresight.studies.spec import Study, StudyError, builtin_study_names, load_study
from boresight.studies.store import read_result, read_trajectory, summary_rows, write_summary

__all__ = [
    "Study", "StudyError", "load_study", "builtin_study_names",
    "Case", "expand_cases", "case_id_of",
    "execute_case", "complexity_metrics",
    "run_sweep", "SweepReport", "SweepError", "make_executor", "LocalPool", "DaskExecutor",
    "InProcess",
    "read_result", "read_trajectory", "summary_rows", "write_summary",
]
