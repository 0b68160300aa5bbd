"""armgym.agents."""
