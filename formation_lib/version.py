"""The library's version, written into every log it saves (:mod:`formation_lib.logs`)."""

__version__ = "0.1.0"
