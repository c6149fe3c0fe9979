"""drake_vmc's robot and scene descriptions (``package://drake_vmc/...``).

This folder is installed as the package ``drake_vmc.models`` (see
pyproject.toml), so the URLs resolve from an installed wheel as from the
source tree; ``drake_vmc.common.robots.ConfigureParser`` registers it.
"""
