"""Benchmarks of frog-env: physics timestep convergence and step rates (run as ``python -m``)."""
