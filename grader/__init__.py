"""shadergrade's grading library: renders student GLSL headlessly and scores it against references."""

__version__ = "0.1.0"
