"""The controller package's nodes: one per file, each with a ``main()``.

They share the plant's :func:`sail_dynamics.nodes.run` (discovery default, exit codes).
"""

from sail_dynamics.nodes import run  # noqa: F401
