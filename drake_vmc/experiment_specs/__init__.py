"""Experiment specs shipped with drake_vmc (``drake_vmc.experiments.specs``)."""
