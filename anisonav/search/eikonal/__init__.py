"""The eikonal solver (engine/eikonal/): the march, its checks, back-tracking and the plans made from its fields."""
