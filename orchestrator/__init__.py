"""Master algorithm, scenarios, results and CLI: knows FMI and names, nothing of physics."""
