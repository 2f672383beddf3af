"""shadergrade's grading service: REST API, persistence and the grading queue, on top of ``grader``."""
