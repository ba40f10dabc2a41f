"""Tools around the graph and the models: recordings, plots, the paper tables, benchmarks."""
