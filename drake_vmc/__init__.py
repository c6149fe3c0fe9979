"""drake_vmc: robust dexterous grasps by virtual model control, on Drake."""

__version__ = "0.1.0"
