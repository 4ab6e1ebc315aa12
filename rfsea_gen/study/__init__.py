"""Design studies: observer robustness to model error and to hardware choices.

A study file (:mod:`rfsea_gen.study.spec`) names the observers' model(s) and
the plant, distributions of the plant's parameter errors, grids of hardware
and design choices, a scenario and a number of Monte Carlo draws. Each draw
designs (or reuses) the observers, runs the plant and records the errors of
every observer (:mod:`rfsea_gen.study.evaluate`), on this process, local
processes or a Dask cluster (:mod:`rfsea_gen.study.execute`), into a tidy
table (:mod:`rfsea_gen.study.table`) and figures
(:mod:`rfsea_gen.study.figures`)::

    from rfsea_gen.study import read_study, run_study, summary
    run = run_study(read_study("derive/studies/unlumped.toml"), workers=2)
    summary(run)["designs"]["rfsea"]["rms"]["kf"]      # percentiles
"""

from .evaluate import OBSERVERS, Task, draw_errors, evaluate
from .execute import CHUNK, StudyRun, run_study, tasks
from .spec import Study, read_study, shipped_study, SHIPPED_STUDIES
from .table import FORMATS, column, columns, csv_text, parquet_bytes, summary

__all__ = ["Study", "StudyRun", "Task", "read_study", "shipped_study", "SHIPPED_STUDIES",
           "run_study", "tasks", "evaluate", "draw_errors", "summary", "csv_text",
           "parquet_bytes", "columns", "column", "FORMATS", "OBSERVERS", "CHUNK"]
