"""armgym.benchmarks."""
