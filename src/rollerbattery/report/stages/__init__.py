"""The stages of the reproduction, one module per part of the paper (the list is
:data:`rollerbattery.report.runner.STAGES`).

Each stage function takes a :class:`~rollerbattery.report.runner.Context` and returns a
:class:`~rollerbattery.report.tables.StageResult`; they compute with the package's public API and write
their figures and data through ``ctx.figure_path`` / ``ctx.data_path``.

* :mod:`~rollerbattery.report.stages.inputs`: Table 2 (the absorber masses);
* :mod:`~rollerbattery.report.stages.modal`: Tables 1, 4, 5 and Figs. 5-7;
* :mod:`~rollerbattery.report.stages.frc`: Figs. 10-13;
* :mod:`~rollerbattery.report.stages.linear_design`: Table 3, Fig. 14 and Tables 4-5 with our designs;
* :mod:`~rollerbattery.report.stages.absorber_laws`: Figs. 3-4;
* :mod:`~rollerbattery.report.stages.transit`: Tables 7-8 and Figs. 16-21;
* :mod:`~rollerbattery.report.stages.nonlinear_design`: Table 6 and Fig. 15;
* :mod:`~rollerbattery.report.stages.animation`: the transit animation (not in the paper);
* :mod:`~rollerbattery.report.stages.operating_speed`: speeds other than the paper's (not in the paper).
"""

__all__: list[str] = []
