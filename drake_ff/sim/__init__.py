"""Running the closed loop: diagram, simulation, guard, limit checks, progress."""
