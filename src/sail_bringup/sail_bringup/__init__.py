"""The sail's node graph: launcher, scenarios, runner, client, graph benchmark."""
