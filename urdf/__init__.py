"""Scene descriptions of the fruit shop as URDF templates (``string.Template`` ``${name}`` parameters).

:func:`render_urdf` fills a template and returns the URDF text; the twin writes it atomically into its cache
folder. Parameters are the only geometry that varies (table size, fruit size and mass, basket colour).
"""

from __future__ import annotations

from importlib.resources import files
from string import Template
from typing import Final

TEMPLATES: Final[tuple[str, ...]] = ("table", "scale", "basket", "button", "fruit_sphere", "fruit_cylinder")


def template_text(name: str) -> str:
    """Returns the raw template ``urdf/<name>.urdf``.

    Raises:
        KeyError: ``name`` is not one of :data:`TEMPLATES`.
    """
    if name not in TEMPLATES:
        raise KeyError(f"unknown scene template {name!r}; allowed: {', '.join(TEMPLATES)}")
    return files(__package__).joinpath(f"{name}.urdf").read_text(encoding="utf-8")


def render_urdf(name: str, **parameters: float | str) -> str:
    """Returns the template ``name`` with its ``${...}`` parameters filled (numbers formatted to 6 digits).

    Raises:
        KeyError: a parameter the template needs is missing.
    """
    values = {key: (f"{value:.6g}" if isinstance(value, float) else str(value)) for key, value in parameters.items()}
    return Template(template_text(name)).substitute(values)
