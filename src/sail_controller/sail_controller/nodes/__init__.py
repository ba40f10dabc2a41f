"""The flight software's nodes: the controller and the power monitor, one per file."""
