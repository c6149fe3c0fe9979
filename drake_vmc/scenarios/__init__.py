"""Scenario YAML files shipped with drake_vmc (``drake_vmc.station.scenario``)."""
