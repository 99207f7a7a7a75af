"""Robot models (double integrator, unicycle, differential drive) and their limits."""
