"""Forward dynamics, controllers, integrators and closed-loop runs."""
