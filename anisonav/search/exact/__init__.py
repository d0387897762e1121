"""Exact searches (engine/exact/): Dijkstra on the heap and the bucket ring, the label-correcting search, accounting, allocation, the battery's searches."""
