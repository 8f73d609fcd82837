"""Measured data: cluster weights, time evolution of the mean degree, volume and packing fraction.

``weights``    load and validate tables of weighed clusters; S1, chi per trial and per (theta, t)
``evolution``  fits of Eq. 2, <k>(t) = k0 + alpha ln(1 + t/t0), to any observable series
``volume``     alpha-shape volume, n, eta, phi; C-particle volumes (torus segment, sphere chain)
``simulated``  the shipped example table, generated from ring-model samples (SIMULATED data)
``api``        ``summarize``: ``tn.experiment.summarize``, the options of ``tanglenet experiment summarize``

See docs/experiment.md.  Nothing here imports matplotlib (figures: ``tanglenet.plotting.experiment``).
"""

from .api import summarize
from .evolution import LogGrowthFit, fit_log_growth, fit_log_growth_table, log_growth
from .volume import Packing, alpha_shape, alpha_shape_volume, packing, sphere_union_volume, torus_segment_volume
from .weights import WeightSummary, bimodality_coefficient, load_weights, summarize_weights

__all__ = ["LogGrowthFit", "fit_log_growth", "fit_log_growth_table", "log_growth", "Packing", "alpha_shape",
           "alpha_shape_volume", "packing", "sphere_union_volume", "torus_segment_volume", "WeightSummary",
           "bimodality_coefficient", "load_weights", "summarize_weights", "summarize"]
