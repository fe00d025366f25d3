"""The physical model: body, mounts, and the one M/K assembly (numpy and CasADi)."""
