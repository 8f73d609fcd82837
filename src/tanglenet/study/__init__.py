"""The study layer: ``tanglenet reproduce`` (:mod:`.reproduce`), its report (:mod:`.report`), the
paper's figures from a run folder (:mod:`.figures`), the DEM stage (:mod:`.dem`) and the figures of
the lifted DEM networks (:mod:`.lift_figures`).  It reads results and calls the analysis and the
renderers of :mod:`tanglenet.plotting`; nothing below it imports it."""
