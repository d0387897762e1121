"""Goal-directed searches (engine/astar/): coarse bounds, bounded A* in a corridor, the prefetch thread, the ellipse certificate and windowed plans."""
