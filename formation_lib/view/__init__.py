"""Presentation: figures, plots, the slider explorer, animation and teaching views.

Everything here reads the model (:mod:`formation_lib`) and draws or explains it; nothing in
the model imports this subpackage.
"""
