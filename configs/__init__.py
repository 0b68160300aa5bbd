"""armgym.configs."""
