"""Controllers as code for a real robot: dependency-free C99 (``uwsnake export-c``).

See docs/hardware.md: how to run the generated controller at a fixed sample time, its memory
and operation counts, and how it is verified against the Python controller.
"""

from uwsnake.export.c_code import (
    EXPORTABLE,
    HEADER_NAME,
    SOURCE_NAME,
    CSources,
    ExportSummary,
    c_controller_sources,
    exportable,
    write_c_controller,
)

__all__ = [
    "EXPORTABLE",
    "HEADER_NAME",
    "SOURCE_NAME",
    "CSources",
    "ExportSummary",
    "c_controller_sources",
    "exportable",
    "write_c_controller",
]
