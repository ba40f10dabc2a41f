"""The plant node (one node per file, each with a ``main()``)."""
