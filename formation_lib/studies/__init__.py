"""Studies beyond the paper: the questions its section VI leaves for future work.

One module per study, each with a compute function that returns data and plot functions
that take that data and an optional ``ax``:

* :mod:`~formation_lib.studies.montecarlo`: random initial conditions, all three modes;
* :mod:`~formation_lib.studies.robustness`: range noise and outliers, and a robust detector;
* :mod:`~formation_lib.studies.methods`: enclosing methods side by side on the same data;
* :mod:`~formation_lib.studies.robots`: N = 2 to 6 followers, sensor count and range;
* :mod:`~formation_lib.studies.real_sensor`: the Khepera III's infrared sensors;
* :mod:`~formation_lib.studies.validity`: where the paper's claims hold, over D and range;
* :mod:`~formation_lib.studies.drives`: the drive rules of two wheels against claim C1;
* :mod:`~formation_lib.studies.obstacles`: cluttered worlds (segmentation, elliptic against
  circular limit cycles), one ellipse or many, the corridor.

:mod:`~formation_lib.studies.batch` runs many scenarios on any
``concurrent.futures.Executor``; ``python -m formation_lib.studies figures`` writes every
study's figures and tables (:mod:`~formation_lib.studies.figures`).
"""

from .batch import RunSummary, SerialExecutor, run_summaries, summarize

__all__ = ["RunSummary", "SerialExecutor", "run_summaries", "summarize"]
